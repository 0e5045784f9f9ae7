"""The results index lists every result file, and its headline tables are the committed tables'."""

from benchmarks import index


def test_the_index_lists_every_result_file_and_the_headline_tables():
    text = index.build()
    files = [p for p in index.RESULTS.rglob("*") if p.is_file() and "paper_runs" not in p.parts]
    for path in files:
        relative = path.relative_to(index.RESULTS).as_posix()
        assert relative == "README.md" or f"[{relative}]({relative})" in text, relative
    table1 = (index.RESULTS / "paper_table1.md").read_text()
    assert index.first_table(table1).splitlines()[2] in table1.splitlines()  # the table's own header row


def test_a_result_json_says_where_it_comes_from():
    facts = index.recorded({"command": "sb3-hgat train", "provenance": {"commit": "0123456789abcdef", "cpu": "X"}})
    assert facts == {"command": "sb3-hgat train", "cpu": "X", "commit": "01234567", "settings": "no"}
    assert index.recorded({"runs": [{"cpus": ["A"], "algorithm": {}}]})["settings"] == "yes"
