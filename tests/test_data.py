"""GCDDataset on sewnb's generated folders (with the split file) and on real GCD specs."""
import json

import pytest

from sewnb.core import config
from sewnb.core.errors import SewnbError
from sewnb.garments import generate_garment
from sewnb.learn.data import GCDDataset
from sewnb.pattern import save_pattern
from sewnb.pattern.folders import read_split


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("gcd")
    ids = [f"rand_{i:04d}" for i in range(6)]
    for i, sid in enumerate(ids):
        save_pattern(generate_garment(["dress", "top", "skirt", "pants", "jumpsuit", "top"][i], rng=i),
                     root / "data" / sid / f"{sid}_specification.json")
    split = {"training": ids[:4], "validation": [f"data/{ids[4]}"], "test": ids[5:]}
    (root / "GarmentCodeData_v2_official_train_valid_test_data_split.json").write_text(json.dumps(split))
    return root, ids


def test_reads_layout_and_splits(folder):
    root, ids = folder
    ds = GCDDataset(root)
    assert ds.ids == ids and len(ds) == 6
    assert [len(GCDDataset(root, s)) for s in ("train", "validation", "test")] == [4, 1, 1]
    assert GCDDataset(root, "training").ids == ids[:4]
    sid, p = next(iter(GCDDataset(root, "validation")))
    assert sid == ids[4] and p.name == sid and "pant_f_l" in p.panels
    panels = list(GCDDataset(root, "test").iter_panels())
    assert len(panels) == ds[5].n_panels and panels[0][0] == ids[5]
    assert read_split(ds.split_file)["train"] == ids[:4]


def test_fingerprint_tracks_the_garments_not_the_location(folder, tmp_path):
    import shutil

    from sewnb.pattern.folders import fingerprint

    root, ids = folder
    copy = tmp_path / "copy"
    shutil.copytree(root, copy)
    assert fingerprint(copy) == fingerprint(root)  # same files elsewhere: same fingerprint
    spec = copy / "data" / ids[0] / f"{ids[0]}_specification.json"
    spec.write_bytes(spec.read_bytes().replace(b"1", b"2", 1))
    assert fingerprint(copy) != fingerprint(root)  # one changed number: a different dataset


def test_errors_name_the_folder(tmp_path):
    with pytest.raises(SewnbError, match="does not exist"):
        GCDDataset(tmp_path / "missing")
    (tmp_path / "a").mkdir()
    with pytest.raises(SewnbError, match="no 'train' list"):
        GCDDataset(tmp_path / "a", "train")
    with pytest.raises(SewnbError, match="unknown split"):
        GCDDataset(tmp_path / "a", "dev")


def test_real_gcd_samples():
    shared = config.shared_data_dir()
    if shared is None:
        pytest.skip("shared/data (real GarmentCodeData samples) is absent")
    ds = GCDDataset(shared / "gcd_samples")
    assert len(ds) == 357
    p = ds[0]
    assert p.n_panels >= 2 and p.name == ds.ids[0]
    assert not [x for x in p.validate() if x.kind == "self_intersection"]
