"""Rig profiles (TOML) and the resource locator (source tree, wheel, PyInstaller bundle)."""
import shutil
import sys
from pathlib import Path

import pytest

from slgui.devices.registry import build_devices, check_profile
from slgui.io import resources
from slgui.io.profiles import PROFILE_VERSION, load_profile, parse_profile, tomllib
from slgui.io.resources import list_profiles, profile_path, resource_path, resources_root

BUNDLED = ("macro-twin", "micro-twin", "bench-emulated", "example-real-rig")


def _base(**over):
    d = {"format": "slgui-rig-profile", "version": 1, "name": "t",
         "twin": {"kind": "macro", "params": {"camera": [160, 120], "projector": [256, 192]}},
         "camera": {"driver": "twin"}, "projector": {"driver": "twin"}}
    d.update(over)
    return d


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_profiles_load_and_check(name):
    p = load_profile(name)
    check_profile(p)
    assert p.name == name and p.version == PROFILE_VERSION
    assert p.driver("camera") != "none" and p.driver("projector") != "none"


def test_default_profile_is_macro_twin_with_thesis_timing():
    p = load_profile()
    assert p.name == "macro-twin"
    assert p.sync["period_us"] == 9800 and p.sync["exposure_us"] == 4800
    assert load_profile("micro-twin").sync["illumination_us"] == 1400


def test_example_real_rig_names_real_drivers():
    p = load_profile("example-real-rig")
    assert [p.driver(r) for r in ("camera", "projector", "trigger", "stage", "focus")] == \
        ["gentl", "hdmi", "serial", "pi-gcs", "pi-gcs"]
    assert p.resolve(p.calibration["rig"]).parent.parent == resource_path("profiles")


@pytest.mark.parametrize("change, message", [
    (dict(format="x"), "format must be"),
    (dict(version=PROFILE_VERSION + 1), "newer than this slgui supports"),
    (dict(bogus=1), "unknown table/key 'bogus'"),
    (dict(name=""), "name must be"),
    (dict(camera={"driver": "none"}), "needs a \\[camera\\]"),
    (dict(projector={"resolution": [1, 2]}), "needs driver"),
    (dict(sync={"period_us": "fast"}), "period_us must be float"),
    (dict(sync={"speed": 1}), "unknown key 'speed'"),
    (dict(acquisition={"mode": "magic"}), "mode must be one of"),
    (dict(acquisition={"averages": 0}), "averages must be >= 1"),
    (dict(twin={"kind": "nano"}), "kind must be"),
    (dict(twin=None), "need a \\[twin\\] table"),
])
def test_schema_errors_are_clear(change, message):
    d = _base(**change)
    if d.get("twin") is None:
        d.pop("twin")
    with pytest.raises(ValueError, match=message):
        parse_profile(d)


def test_real_rig_needs_a_calibration_file():
    d = _base(camera={"driver": "gentl"}, projector={"driver": "hdmi"})
    d.pop("twin")
    with pytest.raises(ValueError, match="needs \\[calibration\\].rig"):
        parse_profile(d)


@pytest.mark.parametrize("role, spec, message", [
    ("camera", {"driver": "webcam"}, "unknown driver 'webcam'"),
    ("camera", {"driver": "twin", "fps": 3}, "has no parameter 'fps'"),
    ("trigger", {"driver": "serial"}, "needs port"),
])
def test_driver_errors_are_clear(role, spec, message):
    p = parse_profile(_base(**{role: spec}))
    with pytest.raises(ValueError, match=message):
        check_profile(p)


def test_invalid_toml_names_the_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("format = \n")
    with pytest.raises(ValueError, match="bad.toml: invalid TOML"):
        load_profile(f)
    with pytest.raises(ValueError, match="unknown rig profile 'nope'"):
        load_profile("nope")


def test_build_devices_of_a_small_twin_profile():
    p = parse_profile(_base(trigger={"driver": "twin"}, stage={"driver": "twin", "limits": [-1, 1]}))
    devs = build_devices(p)
    assert devs.bench is not None and devs.rig is devs.bench.rig
    assert devs.focus is None
    with devs:
        assert all(d.is_open for d in devs.devices())
        assert devs.stage.limits == (-1.0, 1.0)
    assert not any(d.is_open for d in devs.devices())


def test_emulated_bench_profile_opens_real_drivers_on_emulators():
    d = tomllib.loads(profile_path("bench-emulated").read_text())
    d["twin"]["params"] = {"camera": [160, 120], "projector": [256, 192]}
    p = parse_profile(d)
    devs = build_devices(p)
    with devs:
        assert devs.projector.driver == "dlpc350" and devs.trigger.driver == "serial-trigger"
        assert devs.stage.driver == "pi-gcs" and devs.focus.driver == "pi-gcs"
        devs.stage.move_to(1.0)
        devs.focus.move_to(2.0)
        devs.bench.view()
        assert devs.bench.stage_z == pytest.approx(1.0) and devs.bench.focus == pytest.approx(2.0)
    assert devs.emulators == []


def test_resources_in_the_source_tree():
    root = resources_root()
    assert (root / "profiles" / "macro-twin.toml").is_file()
    assert set(BUNDLED) <= set(list_profiles())
    assert resource_path("firmware", "slgui_trigger", "slgui_trigger.ino").is_file()
    with pytest.raises(FileNotFoundError, match="resource not found: nope"):
        resource_path("nope")


def _copy_resources(dst: Path) -> Path:
    dst.mkdir(parents=True)
    shutil.copytree(resources_root() / "profiles", dst / "profiles")
    return dst


def test_resources_env_override(tmp_path, monkeypatch):
    r = _copy_resources(tmp_path / "site")
    monkeypatch.setenv("SLGUI_RESOURCES", str(r))
    assert resources_root() == r


def test_resources_in_a_pyinstaller_bundle(tmp_path, monkeypatch):
    r = _copy_resources(tmp_path / "bundle" / "slgui_resources")
    monkeypatch.delenv("SLGUI_RESOURCES", raising=False)
    monkeypatch.setattr(sys, "_MEIPASS", str(tmp_path / "bundle"), raising=False)
    assert resources_root() == r
    assert load_profile("macro-twin").path.parent == r / "profiles"


def test_resources_in_an_installed_wheel(tmp_path, monkeypatch):
    """No source tree next to the package: the slgui_resources package is used."""
    import importlib.machinery
    import importlib.util

    r = _copy_resources(tmp_path / "site-packages" / "slgui_resources")
    (r / "__init__.py").write_text("")
    monkeypatch.delenv("SLGUI_RESOURCES", raising=False)
    monkeypatch.setattr(resources, "__file__", str(tmp_path / "site-packages" / "slgui" / "io" / "resources.py"))
    spec = importlib.machinery.ModuleSpec("slgui_resources", None, is_package=True)
    spec.submodule_search_locations = [str(r)]
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: spec if name == "slgui_resources" else real(name, *a))
    assert resources_root() == r
