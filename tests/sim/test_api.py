

def test_rig_override_replaces_the_true_geometry_and_keeps_the_optics():
    import numpy as np
    import pytest
    from slgui.sim import TwinRig

    twin = TwinRig.macro(camera=(80, 60))
    moved = twin.rig.with_(T=twin.rig.T + np.array([1.0, 0.0, 0.0]))
    t2 = twin.with_(rig=moved)
    assert np.allclose(t2.rig.T, moved.T) and t2.sensor == twin.sensor
    with pytest.raises(ValueError, match="must be a slgui.core.rig.Rig"):
        twin.with_(rig={"camera": 1})
