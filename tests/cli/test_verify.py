"""``planner verify PLAN.json``: 0 when the certificate holds, 3 when not, 2 for no plan."""

from __future__ import annotations

import json

from planner.cli.main import main


def test_verify_exit_codes(shipped_plan, tmp_path, capsys):
    path = tmp_path / "plan.json"
    shipped_plan("flat").save(path)
    assert main(["verify", str(path)]) == 0
    capsys.readouterr()

    data = json.loads(path.read_text())
    data["footholds"][2][0] += 0.01
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert main(["verify", str(bad)]) == 3
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "footholds[2]" in x)
    assert "must be <=" in line and str(bad) in line

    for target, content in (("missing.json", None), ("text.json", "not json {"),
                            ("array.json", "[1, 2]"), ("other.json", '{"a": 1}')):
        p = tmp_path / target
        if content is not None:
            p.write_text(content)
        assert main(["verify", str(p)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(p) in err and "Traceback" not in err
