"""Problem specs: the YAML files a user writes, read, checked and turned into a
:class:`Problem`.

``loader`` (:func:`load_problem`), ``model`` (the spec's records: robot, gait, CoM path,
solver options), ``sections`` (each section's checks), ``bounds`` (the limits of a valid
value), ``budget`` (the work a spec asks for), ``overrides`` (``--set KEY=VALUE``),
``yaml_io`` (reading YAML with one-line errors), ``shipped`` (the problems in
planner/problems by name), ``fields`` (each section's keys, kinds and defaults, declared once),
``schema`` (the JSON Schema generated from them), ``terrain_input`` (the terrain's forms:
points, CSV file, generators, features) and ``suggest`` (did you mean).

It may import the geometry (the terrain models) and :mod:`planner.errors` (numpy, PyYAML);
never the model, the phase curves or anything above them.
"""
