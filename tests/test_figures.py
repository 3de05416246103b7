import numpy as np
import pytest

from pmwm_pin.analysis import workspace
from pmwm_pin.outputs import figures


def test_workspace_figure_shows_the_families(robots, tmp_path):
    import matplotlib.image as mpimg

    path = figures.workspace_figure(robots["II"], tmp_path / "fig3.png", working_depth=1.3466,
                                    spacing=0.02, n_rays=60)
    img = mpimg.imread(path)
    assert img.shape[0] > 500 and img.shape[1] > 1000
    rgb = (img[..., :3] * 255).round().astype(int)
    colours = {tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for _, c in figures.BINDING_GROUPS}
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
    assert figures.binding_group(name) == fam
