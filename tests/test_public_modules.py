"""Every module imports, and every public module says what it offers (``__all__``).

The book's API reference documents ``__all__`` of each public module (autodoc), so these are
the public names and nothing else; a name listed but missing, or a module that fails to import
(a stale import after a move), fails here rather than in a user's session.
"""

import importlib
import importlib.util
import pkgutil

import pytest

import fricsym

MODULES = sorted(info.name for info in pkgutil.walk_packages(fricsym.__path__, "fricsym."))
PUBLIC = [
    name
    for name in MODULES
    if not any(part.startswith("_") for part in name.split(".")) and name.split(".")[1] not in {"book"}
]


@pytest.mark.parametrize("name", MODULES)
def test_every_module_imports(name):
    assert importlib.import_module(name).__name__ == name


@pytest.mark.parametrize("name", ["fricsym", *PUBLIC])
def test_every_public_module_lists_its_public_names(name):
    module = importlib.import_module(name)
    assert isinstance(getattr(module, "__all__", None), (list, tuple)), f"{name} has no __all__"
    missing = [n for n in module.__all__ if not hasattr(module, n) and importlib.util.find_spec(f"{name}.{n}") is None]
    assert missing == []
    assert not [n for n in module.__all__ if n.startswith("_") and n != "__version__"]
