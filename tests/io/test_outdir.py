"""The output rule (aeroguide.io.outdir): check before writing, no collision without
``overwrite``, staging inside the target, all or nothing, only this run's files removed,
folders and files with the umask's modes."""

from __future__ import annotations

import errno
import os

import pytest

from aeroguide.io import outdir as O
from aeroguide.io.outdir import OutputPathError, Staging, check_output


def listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture
def umask002():
    old = os.umask(0o002)
    yield
    os.umask(old)


# ------------------------------------------------------------------------------ check


def test_a_new_nested_folder_passes_and_nothing_is_created(tmp_path):
    check_output(tmp_path / "a" / "b", files=["x.txt"], bags=["run"])
    assert listing(tmp_path) == []  # the writability probe is gone too


def test_a_file_in_the_way(tmp_path):
    (tmp_path / "f").write_text("mine")
    with pytest.raises(OutputPathError, match=r"f is a file, not a folder$"):
        check_output(tmp_path / "f", files=["x"])
    with pytest.raises(OutputPathError, match=r"cannot create .*f/sub: .*f is a file"):
        check_output(tmp_path / "f" / "sub", files=["x"])
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "figures").write_text("mine")
    with pytest.raises(OutputPathError, match=r"figures is a file; aeroguide writes a folder"):
        check_output(tmp_path / "d", files=["figures/a.png"], overwrite=True)
    (tmp_path / "d" / "report.md").mkdir()
    with pytest.raises(OutputPathError, match=r"report.md is a folder; aeroguide writes a file"):
        check_output(tmp_path / "d", files=["report.md"], overwrite=True)


def test_a_collision_names_the_files_and_only_overwrite_allows_it(tmp_path):
    for name in ("a.txt", "b.txt", "mine.txt"):
        (tmp_path / name).write_text(name)
    with pytest.raises(OutputPathError) as err:
        check_output(tmp_path, files=["a.txt", "b.txt", "c.txt"])
    assert err.value.collision
    assert str(err.value) == f"{tmp_path} already has a.txt, b.txt (from an earlier run?)"
    check_output(tmp_path, files=["a.txt", "b.txt", "c.txt"], overwrite=True)
    check_output(tmp_path, files=["c.txt"])  # other files are no collision


def test_many_collisions_are_summed_up(tmp_path):
    names = [f"f{i}" for i in range(7)]
    for n in names:
        (tmp_path / n).write_text("")
    with pytest.raises(OutputPathError, match=r"f0, f1, f2, f3 and 3 more \(from an earlier"):
        check_output(tmp_path, files=names)


def test_bag_folders(tmp_path):
    (tmp_path / "empty").mkdir()
    check_output(tmp_path / "empty", bags=["."])  # an empty folder takes a bag
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("")
    (bag / "bag_0.mcap").write_text("")
    with pytest.raises(OutputPathError, match=r"bag already has a bag") as err:
        check_output(bag, bags=["."])
    assert err.value.collision
    check_output(bag, bags=["."], overwrite=True)
    with pytest.raises(OutputPathError, match=r"already has bag/ \(from"):
        check_output(tmp_path, bags=["bag", "other"])
    # anything else in a bag folder is never replaced, even with overwrite
    (bag / "notes.txt").write_text("mine")
    with pytest.raises(OutputPathError, match=r"bag holds notes.txt, which a ROS 2 bag") as err:
        check_output(tmp_path, bags=["bag"], overwrite=True)
    assert not err.value.collision
    (bag / "notes.txt").unlink()
    (bag / "sub.mcap").mkdir()  # a folder, even with a bag-like name
    with pytest.raises(OutputPathError, match=r"holds sub.mcap"):
        check_output(bag, bags=["."], overwrite=True)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    try:
        with pytest.raises(OutputPathError) as err:
            check_output(ro / "new", files=["x"])
    finally:
        ro.chmod(0o755)
    assert str(err.value) == (
        f"cannot write into {ro}: the folder is not writable (permission denied)"
    )


# ---------------------------------------------------------------------------- staging


def test_staging_writes_nested_names_and_leaves_nothing_else(tmp_path, umask002):
    out = tmp_path / "new" / "out"
    with Staging(out, files=["figures/a.png", "report.md"]) as st:
        st.file("figures/a.png").write_bytes(b"png")
        st.file("report.md").write_text("report")
    assert listing(tmp_path) == [
        "new", "new/out", "new/out/figures", "new/out/figures/a.png", "new/out/report.md"
    ]  # fmt: skip
    assert st.paths == {"figures/a.png": out / "figures/a.png", "report.md": out / "report.md"}
    for folder in (tmp_path / "new", out, out / "figures"):
        assert folder.stat().st_mode & 0o777 == 0o775
    for f in (out / "figures/a.png", out / "report.md"):
        assert f.stat().st_mode & 0o777 == 0o664


def test_a_failing_writer_removes_only_what_this_run_created(tmp_path):
    with pytest.raises(RuntimeError, match="boom"), Staging(tmp_path / "a" / "b", ["x"]) as st:
        st.file("x").write_text("half")
        raise RuntimeError("boom")
    assert listing(tmp_path) == []
    (tmp_path / "keep").mkdir()
    (tmp_path / "keep" / "x").write_text("old")
    (tmp_path / "keep" / "mine").write_text("mine")
    with pytest.raises(KeyboardInterrupt), Staging(tmp_path / "keep", ["x"], overwrite=True) as st:
        st.file("x").write_text("new")
        raise KeyboardInterrupt
    assert listing(tmp_path) == ["keep", "keep/mine", "keep/x"]
    assert (tmp_path / "keep" / "x").read_text() == "old"


def test_a_failure_while_moving_puts_the_old_files_back(tmp_path, monkeypatch):
    for name in ("a", "b", "mine"):
        (tmp_path / name).write_text(f"old {name}")
    real = os.replace

    def flaky(src, dst):
        if str(dst).endswith("/b") and "new" in str(src):
            raise OSError(errno.ENOSPC, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(O.os, "replace", flaky)
    with pytest.raises(OSError) as err, Staging(tmp_path, ["c", "a", "b"], overwrite=True) as st:
        for name in ("c", "a", "b"):
            st.file(name).write_text(f"new {name}")
    assert O.describe_os_error(err.value) == "no space left on the device"
    assert listing(tmp_path) == ["a", "b", "mine"]
    assert [(tmp_path / n).read_text() for n in ("a", "b")] == ["old a", "old b"]


def test_a_bag_entry_gets_the_umask_mode_and_an_existing_bag_is_replaced(tmp_path, umask002):
    def write(st, name, files):
        staged = st.bag(name)
        staged.mkdir(mode=0o700)  # as mkdtemp, or rosbags' 0o755
        for f in files:
            (staged / f).write_text(f)

    with Staging(tmp_path, bags=["run"]) as st:
        write(st, "run", ["metadata.yaml", "run.mcap"])
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o775
    with Staging(tmp_path / "run", bags=["."], overwrite=True) as st:
        assert st.bag(".").name == "run"  # rosbags names the storage file after the folder
        write(st, ".", ["metadata.yaml", "run_0.mcap"])
    assert listing(tmp_path) == ["run", "run/metadata.yaml", "run/run_0.mcap"]


def test_the_current_folder_is_a_target(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine").write_text("mine")
    with Staging(".", files=["x"]) as st:
        st.file("x").write_text("x")
    with pytest.raises(OutputPathError, match=rf"^{tmp_path} already has x"):
        check_output(".", files=["x"])
    assert listing(tmp_path) == ["mine", "x"]


def test_undeclared_names_are_refused(tmp_path):
    with pytest.raises(KeyError), Staging(tmp_path, ["x"]) as st:
        st.file("y")
    with pytest.raises(KeyError), Staging(tmp_path, bags=["b"]) as st:
        st.bag("x")
    assert listing(tmp_path) == []


def test_words_for_errors_and_sizes():
    assert O.describe_os_error(OSError(errno.EROFS, "x")) == "the file system is read-only"
    assert O.describe_os_error(OSError(errno.EXDEV, "Invalid cross-device link")) == (
        "invalid cross-device link"
    )
    assert [O.format_size(n) for n in (0, 1500, 99_940, 2_070_000, 5 * 10**12)] == [
        "0 B", "1.5 kB", "99.9 kB", "2.07 MB", "5000 GB"
    ]  # fmt: skip
