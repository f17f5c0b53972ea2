"""Problem specs: the YAML files a user writes, read, checked and turned into a
:class:`Problem`.

``model`` (the records, pydantic dataclasses with the physics rules as validators), ``loader``
(:func:`load_problem`, the cross-section checks), ``terrain_input`` (the terrain's forms: points,
CSV file, generators, features), ``issues`` (pydantic's errors as one-line SpecErrors),
``schema`` (the JSON Schema generated from the models), ``overrides`` (``--set KEY=VALUE``),
``shipped`` (the problems in planner/problems by name), ``bounds`` (the limits of a valid
value) and ``suggest`` (did you mean). The YAML reader is :mod:`planner.yaml_io`; the work a
spec asks for, :mod:`planner.planners.budget`.

It may import the geometry (the terrain models), :mod:`planner.errors` and
:mod:`planner.yaml_io` (numpy, PyYAML, pydantic); never the model or anything above it.
"""
