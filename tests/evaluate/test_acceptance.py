"""VDI/VDE 2634-2 acceptance: quantities on synthetic artefacts, and the twin CLI report."""
import json
import re

import numpy as np
import pytest

from slgui.cli.main import main
from slgui.core.evaluate.acceptance import (Artefacts, Limits, MeasuringVolume,
                                            ballbar_positions, check_artefacts,
                                            plane_positions, run_acceptance, sphere_positions)

VOL = MeasuringVolume((80.0, 60.0, 30.0), (0.0, 0.0, 356.0))
ART = Artefacts(sphere_diameter=15.0, ballbar_length=40.0, ballbar_diameter=10.0,
                plane_length=60.0)


def _cap(c, r, n, rng, noise=0.0):
    th = np.radians(rng.uniform(0, 70, n))
    ph = rng.uniform(0, 2 * np.pi, n)
    d = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), -np.cos(th)], 1)
    return np.asarray(c) + (r + rng.normal(0, noise, n))[:, None] * d


def test_positions_follow_the_standard():
    assert VOL.L0 == pytest.approx(np.sqrt(80 ** 2 + 60 ** 2 + 30 ** 2))
    sp = sphere_positions(VOL, 7.5, 10)
    assert len(sp) == 10 and len({tuple(np.round(p, 6)) for p in sp}) == 10
    for p in sp:
        assert np.all(np.abs(p - VOL.center) <= VOL.half - 7.5 + 1e-9)
    bb = ballbar_positions(VOL, 40.0, 5.0)
    assert len(bb) == 7
    assert sum(abs(d[2]) > 0.1 and abs(d[0]) > 0.1 and abs(d[1]) > 0.1 for _, d in bb) == 4
    assert len(plane_positions(VOL)) == 6
    assert check_artefacts(VOL, ART) == []
    bad = check_artefacts(VOL, Artefacts(5.0, 20.0, 10.0, 30.0))
    assert len(bad) == 3 and "0.1-0.2 L0" in bad[0]
    with pytest.raises(ValueError, match="at least 10"):
        sphere_positions(VOL, 7.5, 8)
    with pytest.raises(ValueError, match="does not fit"):
        ballbar_positions(MeasuringVolume((30.0, 30.0, 10.0), (0, 0, 356.0)), 40.0, 5.0)


def test_quantities_on_synthetic_scans():
    rng = np.random.default_rng(0)
    size_err, spacing_err = 0.02, -0.03

    def sphere(c):
        pts = _cap(c, ART.sphere_diameter / 2 + size_err / 2, 4000, rng, noise=0.005)
        pts[:6] += [0, 0, -0.5]                 # 0.15 % spikes: inside the allowance
        return pts

    def ballbar(c, d):
        half = (ART.ballbar_length + spacing_err) / 2
        return (_cap(c - half * d, 5.0, 3000, rng, 0.004), _cap(c + half * d, 5.0, 3000, rng, 0.004))

    def plane(c, n):
        u = np.cross(n, [1.0, 0, 0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        a, b = rng.uniform(-30, 30, (2, 5000))
        return c + a[:, None] * u + b[:, None] * v + rng.normal(0, 0.004, 5000)[:, None] * n

    lim = Limits(pf=0.05, ps=0.03, sd=0.05, f=0.05)
    res = run_acceptance(VOL, ART, lim, sphere, ballbar, plane)
    s = res.summary()
    assert s["PS"]["value"] == pytest.approx(size_err, abs=0.003)
    assert s["SD"]["value"] == pytest.approx(spacing_err, abs=0.003)
    assert 0.02 < s["PF"]["value"] < 0.05           # ~ +-4 sigma of 5 um noise
    assert 0.02 < s["F"]["value"] < 0.05
    assert s["PF"]["positions"] == 10 and s["SD"]["positions"] == 7 and s["F"]["positions"] == 6
    assert all(r.excluded == int(0.003 * r.points / 0.997) or r.excluded > 0 for r in res.rows
               if r.quantity == "PF")
    assert res.passed
    tight = run_acceptance(VOL, ART, Limits(pf=0.05, ps=0.01, sd=0.05, f=0.05), sphere)
    assert not tight.passed and not tight.summary()["PS"]["passed"]
    json.dumps(res.to_dict(), default=float)
    with pytest.raises(ValueError, match="no measurement"):
        run_acceptance(VOL, ART, lim)


def test_cli_micro_twin_report(tmp_path, capsys):
    out = tmp_path / "acc.html"
    # a coarse 96x96 camera (speed): limits loosened from the 512x512 profile spec
    rc = main(["acceptance", "--sim", "--rig", "micro", "--camera", "96x96", "--report",
               str(out), "--json", str(tmp_path / "acc.json"), "--mpe", "0.003,0.002,0.002,0.003"])
    assert rc == 0
    text = out.read_text()
    for name in ("Probing error, form (PF)", "Probing error, size (PS)",
                 "Sphere-spacing error (SD)", "Flatness measurement error (F)", "limit (MPE)"):
        assert name in text
    assert (tmp_path / "acc.pdf").read_bytes().startswith(b"%PDF")
    d = json.loads((tmp_path / "acc.json").read_text())
    assert set(d["summary"]) == {"PF", "PS", "SD", "F"}
    assert d["passed"] is True, d["summary"]
    assert len(re.findall(r"data:image/png;base64", text)) == 4
    o = capsys.readouterr().out
    assert "overall: PASS" in o


@pytest.mark.parametrize("argv,msg", [
    (["acceptance", "--rig", "macro"], "--sim"),
    (["acceptance", "--sim", "--spheres", "5"], "at least 10"),
    (["acceptance", "--sim", "--mpe", "1,2"], "--mpe"),
    (["acceptance", "--sim", "--report", "x.txt"], ".html"),
])
def test_cli_bad_input(argv, msg, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert msg in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
