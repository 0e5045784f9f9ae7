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


def test_the_readme_states_the_glance_table_as_the_run_jsons_give_it():
    """Every row of the README's results at a glance, and what the runs cost, as the committed
    run JSONs give them today: a re-run or a new run that changes a number fails this until the
    README says it (rebuild with ``python -m benchmarks.paper --table 1 --aggregate-only``)."""
    from benchmarks.paper_tables import glance_markdown

    readme = (index.RESULTS.parents[1] / "README.md").read_text()
    glance = glance_markdown()
    rows = [line for line in glance.splitlines() if line.startswith("|")]
    assert len(rows) >= 6 and all(row in readme.splitlines() for row in rows), rows
    cost = " ".join(line for line in glance.splitlines() if line and not line.startswith("|"))
    assert cost.rstrip(".") in " ".join(readme.split()), cost
    assert glance in (index.RESULTS / "paper_glance.md").read_text()
