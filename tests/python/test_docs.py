"""Generated documentation must not drift from the code."""

from pathlib import Path

from swarmsmc.scenario import schema_markdown

ROOT = Path(__file__).resolve().parents[2]


def test_scenario_reference_is_current():
    """docs/scenario.md is exactly what the schema generates (regenerate it if not)."""
    doc = ROOT / "docs" / "scenario.md"
    assert doc.read_text(encoding="utf-8") == schema_markdown(), (
        "docs/scenario.md is stale: python -c 'from swarmsmc.scenario import schema_markdown;"
        ' open("docs/scenario.md", "w").write(schema_markdown())\''
    )


def test_every_schema_key_is_in_the_reference():
    """Each key of SCHEMA (one level down) appears in the reference."""
    from swarmsmc._schema import Table
    from swarmsmc.scenario import SCHEMA

    text = schema_markdown()
    for k, v in SCHEMA.items():
        if isinstance(v, Table):
            for f in v.fields:
                assert f"`{k}.{f}`" in text or f"[{k}.{f}]" in text, f"{k}.{f}"
