"""The JSON Schema (draft 2020-12) of a problem spec, generated from the pydantic models; it
ships as ``planner/spec.schema.json`` (``planner schema``) for editors using yaml-language-server
(``# yaml-language-server: $schema=...``). It checks keys, types and single-value bounds; the
cross-field rules are the loader's."""

import json
from pathlib import Path
from typing import Any, Union

from pydantic import TypeAdapter

from ..geometry.generators import GENERATORS
from .loader import Document
from .terrain_input import TerrainCsv, TerrainFeatures, TerrainPoints, generator_model

#: The schema shipped with the package.
SCHEMA_FILE = Path(__file__).resolve().parent.parent / "spec.schema.json"
#: The schema's identifier (a URN: the file has no home on the web; editors read it by path).
ID = "urn:planner:spec.schema.json"
_REFS = "#/$defs/{model}"


def _tidy(node: Any) -> Any:
    """Without pydantic's generated titles (the descriptions say what a key is); ``x-ref``
    (a reference pydantic cannot resolve while generating) made ``$ref``."""
    if isinstance(node, dict):
        return {("$ref" if k == "x-ref" else k): _tidy(v) for k, v in node.items()
                if not (k == "title" and isinstance(v, str))}
    return [_tidy(v) for v in node] if isinstance(node, list) else node


def spec_schema() -> dict[str, Any]:
    """The JSON Schema of a problem spec."""
    top = TypeAdapter(Document).json_schema(ref_template=_REFS)
    generators = [generator_model(name) for name in GENERATORS]
    forms = TypeAdapter(Union[(TerrainPoints, TerrainCsv, *generators, TerrainFeatures)])
    terrain = forms.json_schema(ref_template=_REFS)
    defs = {**top.pop("$defs"), **terrain.pop("$defs")}
    defs["generator"] = {"oneOf": [{"$ref": _REFS.format(model=g.__name__)} for g in generators]}
    defs["terrain"] = {"description": "the ground profile: points, csv, generator or features",
                       **terrain}
    return _tidy({"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": ID, **top,
                  "$defs": defs}) | {"title": "planner problem spec"}


def schema_text() -> str:
    """:func:`spec_schema` as the shipped file holds it."""
    return json.dumps(spec_schema(), indent=2) + "\n"
