"""The generator widget: setting a slider or the family redraws the pattern and its artists."""
import matplotlib

matplotlib.use("Agg")

import numpy as np

from sewnb.widgets.garment import garment_for, garment_widget


def test_garment_for_overrides_design():
    short = garment_for("skirt", {"skirt.length": 30.0, "skirt.kind": "straight"})
    long = garment_for("skirt", {"skirt.length": 90.0, "skirt.kind": "straight"})
    h = lambda p: np.ptp(p.panels["skirt_front"].vertices[:, 1])
    assert h(long) - h(short) > 50


def test_widget_redraws_on_slider_and_family():
    widget, ctl = garment_widget("dress")
    assert widget is not None and ctl.redraws == 1
    before, n_before = ctl.outline(), ctl.pattern.n_panels
    ctl.dropdowns["skirt.kind"].value = "straight"
    ctl.sliders["skirt.length"].value = 30.0
    after = ctl.outline()
    assert ctl.redraws == 3
    assert any(a.shape != b.shape or not np.allclose(a, b) for a, b in zip(before, after))
    ctl.dropdowns["skirt.kind"].value = "gores"
    ctl.sliders["skirt.n_gores"].value = 12
    assert sum(k.startswith("skirt_panel_") for k in ctl.pattern.panels) == 12
    assert ctl.pattern.n_panels > n_before
    ctl.family.value = "pants"
    assert "pant_f_l" in ctl.pattern.panels and "left_ftorso" not in ctl.pattern.panels
    assert len(ctl.ax3d.lines) >= ctl.pattern.n_panels  # one outline per placed panel
