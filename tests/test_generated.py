"""The committed generated module (fricsym/formulas/_generated.py and .json) matches the derive layer.

One test on purpose (one xdist worker): it derives and lambdifies every formula again
(about a minute) and compares the text with the committed file. When it fails, run
``python -m fricsym generate`` and commit the rewritten file.
"""

from fricsym._lambdify import GENERATED, STALE_MESSAGE, source_hash, write
from fricsym.formulas import _generated


def test_generated_module_is_fresh(tmp_path):
    assert _generated.SOURCE_HASH == source_hash(), (
        f"{STALE_MESSAGE} (the derive modules, fricsym/_lambdify.py or the sympy version changed)"
    )
    fresh = tmp_path / GENERATED.name
    write(fresh)
    for committed in (GENERATED, GENERATED.with_suffix(".json")):
        assert (tmp_path / committed.name).read_text(encoding="utf-8") == committed.read_text(encoding="utf-8"), (
            f"{STALE_MESSAGE} (regenerating changes {committed.name})"
        )
