"""pyproject.toml is the single source of dependencies; environment.yml must agree with it."""
import re

import tomllib
import yaml

from sewnb.core.config import REPO_DIR


def test_environment_yml_installs_the_package_with_its_extras():
    env = yaml.safe_load((REPO_DIR / "environment.yml").read_text())
    deps = env["dependencies"]
    assert "python=3.11" in deps and "pip" in deps
    pip = next(d["pip"] for d in deps if isinstance(d, dict) and "pip" in d)
    py = tomllib.loads((REPO_DIR / "pyproject.toml").read_text())
    extras = set(py["project"]["optional-dependencies"])
    install = [p for p in pip if p.startswith("-e .")]
    assert install, "environment.yml must pip-install the package"
    listed = set(re.search(r"\[(.*)\]", install[0]).group(1).split(","))
    assert listed == extras, f"environment.yml installs extras {listed}, pyproject has {extras}"
    # the pinned CPU torch comes first, and satisfies the package's torch requirement
    assert pip[0] == "torch==2.13.0"
    torch_req = next(d for d in py["project"]["dependencies"] if d.startswith("torch"))
    assert torch_req == "torch>=2.4"
    # nothing else is listed by hand in environment.yml: pyproject is the one source
    assert len(pip) == 2


def test_makefile_installs_pinned_torch_before_the_package():
    mk = (REPO_DIR / "Makefile").read_text()
    assert mk.index('pip install -q "$(TORCH)"') < mk.index('pip install -q -e ".[notebooks,test]"')
    assert "TORCH  ?= torch==2.13.0" in mk
    ci = (REPO_DIR / ".ci" / "run").read_text()
    assert "make test" in ci


def test_every_import_of_the_package_is_declared():
    """Third-party modules imported by sewnb/ must be declared in pyproject (runtime or extras)."""
    import ast
    import sys

    py = tomllib.loads((REPO_DIR / "pyproject.toml").read_text())
    reqs = py["project"]["dependencies"] + sum(py["project"]["optional-dependencies"].values(), [])
    declared = {re.split(r"[<>=!~; \[]", r)[0].lower().replace("-", "_") for r in reqs}
    alias = {"sklearn": "scikit_learn", "mpl_toolkits": "matplotlib", "yaml": "pyyaml",
             "mapbox_earcut": "mapbox_earcut", "nbformat": "nbconvert", "nbclient": "nbclient",
             "IPython": "ipykernel", "ipywidgets": "ipywidgets", "embreex": "embreex"}
    missing = set()
    for f in (REPO_DIR / "sewnb").rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else []
            for n in names:
                top = n.split(".")[0]
                if top == "sewnb" or top in sys.stdlib_module_names:
                    continue
                if alias.get(top, top).lower() not in declared:
                    missing.add(f"{top} ({f.relative_to(REPO_DIR)})")
    assert not missing, f"imported but not declared in pyproject.toml: {sorted(missing)}"
