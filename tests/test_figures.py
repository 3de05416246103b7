import numpy as np
import pytest

from pmwm_pin.analysis import workspace
from pmwm_pin.outputs import figures, legend


def test_workspace_figure_shows_the_families(robots, tmp_path):
    import matplotlib.image as mpimg

    path = figures.workspace_figure(robots["II"], tmp_path / "fig3.png", working_depth=1.3466,
                                    spacing=0.02, n_rays=60)
    img = mpimg.imread(path)
    assert img.shape[0] > 500 and img.shape[1] > 1000
    rgb = (img[..., :3] * 255).round().astype(int)
    colours = {tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for _, c in legend.BINDING_GROUPS}
    present = {c for c in colours if (np.abs(rgb - c).sum(axis=2) < 6).sum() > 200}
    assert len(present) >= 4  # several binding families are drawn in their colours
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig3.png"]


@pytest.mark.parametrize(("name", "fam"), [("leg2_slide lower", 0), ("leg2_slide upper", 1),
                                           ("leg3_sz upper", 2), ("leg1_ux lower", 3),
                                           ("central_uy upper", 4), ("central_slide lower", 5),
                                           ("tool_roll upper", 6), ("parallel singularity", 7),
                                           ("self-collision", 8)])
def test_families(name, fam):
    assert name in workspace.CONSTRAINTS
    assert legend.binding_group(name) == fam


def test_the_legend_gives_the_designs_own_joint_ranges():
    """Table II's ±25° / ±20° are case II's; another design's ranges are its own."""
    import math

    from pmwm_pin.design import Design

    paper = legend.binding_labels(Design.case("II"))
    assert "spherical joint ±25°" in paper and "universal joint ±20°" in paper
    other = Design.case("II", spherical_range=(-math.radians(30), math.radians(30)),
                        universal_range=(math.radians(-10), math.radians(15)))
    labels = legend.binding_labels(other)
    assert "spherical joint ±30°" in labels and "universal joint [-10°, 15°]" in labels
    assert len(labels) == len(legend.BINDING_GROUPS)
