"""atomic_path / atomic_directory publish their results with the umask's mode, not mkstemp's 0600."""

import os
import stat

import pytest

from brachiation_mj.atomic import atomic_directory, atomic_path, cache_entry


@pytest.fixture(params=[0o022, 0o077, 0o002])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_atomic_path_gives_the_umask_mode_of_a_new_file(tmp_path, umask):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")  # what open() gives under this umask
    target = tmp_path / "result.txt"
    with atomic_path(target) as tmp:
        assert _mode(tmp) == 0o600  # mkstemp's mode while being written
        tmp.write_text("result")
    assert _mode(target) == 0o666 & ~umask == _mode(plain)
    assert {0o022: 0o644, 0o077: 0o600, 0o002: 0o664}[umask] == _mode(target)
    assert os.umask(umask) == umask  # the umask is left as it was


def test_atomic_path_replacing_an_existing_file_gets_the_new_file_mode(tmp_path, umask):
    target = tmp_path / "result.txt"
    target.write_text("old")
    target.chmod(0o600)
    with atomic_path(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"
    assert _mode(target) == 0o666 & ~umask


def test_atomic_directory_gives_the_umask_mode_of_a_new_directory(tmp_path, umask):
    plain = tmp_path / "plain"
    plain.mkdir()
    out = tmp_path / "outputs"
    with atomic_directory(out) as tmp:
        assert _mode(tmp) == 0o700
        (tmp / "report.md").write_text("r")
        with atomic_path(tmp / "video.mp4") as t:
            t.write_bytes(b"\0")
    assert _mode(out) == 0o777 & ~umask == _mode(plain)
    assert {0o022: 0o755, 0o077: 0o700, 0o002: 0o775}[umask] == _mode(out)
    for name in ("report.md", "video.mp4"):
        assert _mode(out / name) == 0o666 & ~umask, name


# -- output paths are checked before anything is written, and nothing of the user's is replaced


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_a_plain_file_is_never_replaced_by_a_folder_output(tmp_path, monkeypatch):
    from brachiation_mj.errors import OutputPathError

    mine = tmp_path / "notes.txt"
    mine.write_text("keep me")
    with pytest.raises(OutputPathError, match="'.*notes.txt' is a file; it must be a folder"):
        with atomic_directory(mine) as tmp:
            (tmp / "x").write_text("x")
    assert mine.read_text() == "keep me" and _listing(tmp_path) == ["notes.txt"]
    # nor the current folder, nor one holding it (it cannot be swapped out from under the process)
    monkeypatch.chdir(mine.parent)
    for target in (".", str(tmp_path), str(tmp_path.parent)):
        with pytest.raises(OutputPathError, match="is the current folder or holds it"):
            with atomic_directory(target):
                pass
    assert _listing(tmp_path) == ["notes.txt"]


def test_a_folder_is_never_replaced_by_a_file_output(tmp_path):
    from brachiation_mj.errors import OutputPathError

    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "a.csv").write_text("1")
    with pytest.raises(OutputPathError, match="'.*results' is a folder; it must be a file"):
        with atomic_path(tmp_path / "results") as tmp:
            tmp.write_text("x")
    assert _listing(tmp_path) == ["results", "results/a.csv"]


@pytest.mark.parametrize("kind", ["file", "folder", "files_in"])
def test_an_output_inside_a_file_names_the_file(tmp_path, kind):
    from brachiation_mj.atomic import check_output
    from brachiation_mj.errors import OutputPathError

    (tmp_path / "f").write_text("keep me")
    with pytest.raises(OutputPathError, match=r"--out '.*f/sub/x.png' cannot be written: '.*/f' is a file"):
        check_output(tmp_path / "f" / "sub" / "x.png", kind=kind, name="--out")
    assert _listing(tmp_path) == ["f"] and (tmp_path / "f").read_text() == "keep me"
    assert isinstance(OutputPathError("x"), OSError)  # callers catching OSError still catch it


def test_an_unwritable_place_is_refused_before_any_work(tmp_path):
    from brachiation_mj.atomic import check_output
    from brachiation_mj.errors import OutputPathError

    with pytest.raises(OutputPathError, match="no new entry can be made in '/proc'"):
        check_output("/proc/brachiation_mj_out", kind="folder", name="--out")
    # a writable place: nothing is left of the probe, and the path is returned as given
    assert check_output(tmp_path / "new" / "deeper", kind="folder") == tmp_path / "new" / "deeper"
    assert _listing(tmp_path) == []
    with pytest.raises(ValueError, match="kind must be one of"):
        check_output(tmp_path, kind="dir")


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_a_cache_entry_published_first_is_kept_and_never_moved(tmp_path):
    """Two writers of the same cache entry (a sweep's workers building one solver): the first
    entry stays where it is, inode and content, and the second writer's copy is dropped."""
    entry = tmp_path / "cache" / "key"
    with cache_entry(entry) as tmp:
        (tmp / "lib.so").write_text("first")
    inode = (entry / "lib.so").stat().st_ino
    with open(entry / "lib.so") as reader:  # a reader holding the first entry open meanwhile
        with cache_entry(entry) as tmp:
            (tmp / "lib.so").write_text("second")
        assert reader.read() == "first"
    assert (entry / "lib.so").read_text() == "first" and (entry / "lib.so").stat().st_ino == inode
    assert _leftovers(entry.parent) == [] and sorted(p.name for p in entry.iterdir()) == ["lib.so"]


def test_a_failed_cache_entry_leaves_nothing(tmp_path):
    entry = tmp_path / "key"
    with pytest.raises(RuntimeError, match="compiler failed"):
        with cache_entry(entry) as tmp:
            (tmp / "half.so").write_text("x")
            raise RuntimeError("compiler failed")
    assert not entry.exists() and _leftovers(tmp_path) == []


def test_a_cache_entry_over_a_file_is_an_error_and_leaves_the_file(tmp_path):
    entry = tmp_path / "key"
    entry.write_text("not a folder")
    with pytest.raises(OSError):
        with cache_entry(entry) as tmp:
            (tmp / "lib.so").write_text("x")
    assert entry.read_text() == "not a folder" and _leftovers(tmp_path) == []
