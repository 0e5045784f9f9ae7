"""The package's layers point one way: application -> algorithms -> networks -> env adapter, and
the library never imports the tasks (sb3_hgat.envs), the tuning or the benchmarks."""

import ast
from pathlib import Path

import pytest

import sb3_hgat

LAYERS = {  # a module may import its own layer and the ones below
    "env adapter": ["layout", "graph_obs", "physics", "mpe", "vec_env", "registry", "normalize"],
    "networks": ["hgat", "relation", "team_attention", "extractors", "policies"],
    "algorithms": ["buffers", "team", "hgat_sac", "baselines", "maddpg"],
    "application": [
        "provenance",
        "evaluation",
        "recipes",
        "settings",
        "models",
        "checkpoints",
        "training",
        "curriculum",
        "experiment",
        "attention_plot",
        "cli",
        "__main__",
        "__init__",
    ],
}
RANK = {module: rank for rank, modules in enumerate(LAYERS.values()) for module in modules}
NEVER = ("envs", "tune", "benchmarks", "sb3_hgat.envs", "sb3_hgat.tune")
OPTIONAL_PARTS = {("cli", "sb3_hgat.tune.cli")}  # `sb3-hgat tune` hands over to the [tune] extra
CORE = sorted(Path(sb3_hgat.__file__).parent.glob("*.py"))


def imported(path: Path) -> list[str]:
    """Every module ``path`` imports, at module level or inside functions."""
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.append(node.module)
    return names


def test_every_library_module_has_a_layer():
    assert {path.stem for path in CORE} == set(RANK)


@pytest.mark.parametrize("path", CORE, ids=lambda path: path.stem)
def test_a_module_imports_only_its_layer_and_those_below_and_never_the_tasks(path):
    for name in set(imported(path)) - {n for module, n in OPTIONAL_PARTS if module == path.stem}:
        assert not any(name == bad or name.startswith(bad + ".") for bad in NEVER), f"{path.stem} imports {name}"
        if name.startswith("sb3_hgat."):
            target = name.split(".")[1]
            assert RANK[target] <= RANK[path.stem], f"{path.stem} ({RANK[path.stem]}) imports {name} ({RANK[target]})"
