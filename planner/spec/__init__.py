"""Problem specs, YAML files read, checked and turned into a :class:`Problem`: ``model`` (the
pydantic records, physics rules as validators), ``loader`` (:func:`load_problem`, cross-section
checks), ``terrain_input`` (points, CSV, generators, features), ``issues`` (pydantic's errors as
one-line SpecErrors), ``schema`` (the JSON Schema) and ``bounds`` (limits). "Did you mean" is
:mod:`planner.errors`', ``--set`` :mod:`planner.overrides`', the shipped problems
:mod:`planner.problems`'.

It may import the geometry (the terrain models), :mod:`planner.errors` and
:mod:`planner.yaml_io` (numpy, PyYAML, pydantic); never the model or anything above it.
"""
