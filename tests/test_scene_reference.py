"""docs/scene-reference.md is generated from the scene model and must not go stale."""
from quanta_jax.scenes.reference import PAGE, reference_text


def test_the_scene_reference_page_is_current():
    assert PAGE.read_text() == reference_text(), (
        "docs/scene-reference.md is stale: run python -m quanta_jax.scenes.reference --write")


def test_every_key_of_every_table_is_listed():
    import dataclasses

    from quanta_jax.scenes.reference import TABLES

    text = reference_text()
    for _, cls in TABLES:
        for f in dataclasses.fields(cls):
            assert f"| `{f.name}` |" in text, (cls.__name__, f.name)
