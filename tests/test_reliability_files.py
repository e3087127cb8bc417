"""Writes go to what the user named: symlink targets updated, pipes and devices written
through, other special files refused, folders fsynced, failed writes leave the old file."""

import errno
import os
import socket
import stat
import threading

import pytest

from suspensionlab.cli import main
from suspensionlab.common import files
from suspensionlab.common.files import (
    atomic_write_bytes,
    check_output_file,
    check_output_folder,
)
from suspensionlab.common.validation import InputError


def test_symlink_target_is_updated_and_link_kept(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "target.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    atomic_write_bytes(link, b"new")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_bytes() == b"new"
    assert sorted(p.name for p in (tmp_path / "real").iterdir()) == ["target.json"]


def test_chain_of_symlinks_and_dangling_link(tmp_path):
    target = tmp_path / "t.bin"
    mid = tmp_path / "mid"
    mid.symlink_to(target)                       # dangling until written
    top = tmp_path / "top"
    top.symlink_to(mid)
    atomic_write_bytes(top, b"abc")
    assert target.read_bytes() == b"abc" and top.is_symlink() and mid.is_symlink()


def test_cli_json_through_symlink(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "target.json").write_text("{}")
    (tmp_path / "link.json").symlink_to("target.json")
    assert main(["evaluate", "--controller", "passive", "--k", "1", "--json", "link.json"]) == 0
    assert (tmp_path / "link.json").is_symlink()
    assert '"format": "suspensionlab-evaluation"' in (tmp_path / "target.json").read_text()


def test_fifo_is_written_through(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    data = os.urandom(200_000)                   # more than a pipe buffer: several writes
    atomic_write_bytes(fifo, data)
    reader.join(timeout=10)
    assert got == [data]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still a pipe, not replaced


def _char_device(tmp_path, name, minor):
    """A private node of /dev/null (minor 3) or /dev/full (minor 7), so that a regression
    can only replace this copy, never the system's."""
    path = tmp_path / name
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, minor))
        with open(path, "wb"):
            pass
    except OSError as exc:
        pytest.skip(f"cannot make a device node here ({exc})")
    return path


def test_character_device_written_directly(tmp_path):
    null = _char_device(tmp_path, "null", 3)
    atomic_write_bytes(null, b"x" * 10)
    assert stat.S_ISCHR(os.stat(null).st_mode)
    full = _char_device(tmp_path, "full", 7)
    with pytest.raises(OSError) as info:
        atomic_write_bytes(full, b"x" * 10)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(full)
    assert stat.S_ISCHR(os.stat(full).st_mode)


def test_cli_simulate_to_full_device_exits_2(tmp_path, capsys):
    full = _char_device(tmp_path, "full", 7)
    assert main(["simulate", "--duration", "0.1", "--out", str(full)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "No space left on device" in err and str(full) in err
    assert stat.S_ISCHR(os.stat(full).st_mode)


def test_socket_and_folder_refused(tmp_path):
    sock_path = tmp_path / "s"
    s = socket.socket(socket.AF_UNIX)
    try:
        s.bind(str(sock_path))
        with pytest.raises(InputError, match="socket"):
            atomic_write_bytes(sock_path, b"x")
        with pytest.raises(InputError, match="socket"):
            check_output_file(sock_path, "--json")
    finally:
        s.close()
    with pytest.raises(IsADirectoryError):
        atomic_write_bytes(tmp_path, b"x")


def test_file_in_the_way_is_named(tmp_path):
    (tmp_path / "afile").write_text("")
    with pytest.raises(NotADirectoryError) as info:
        atomic_write_bytes(tmp_path / "afile" / "sub" / "x.npz", b"x")
    assert info.value.filename == str(tmp_path / "afile")
    with pytest.raises(InputError, match="afile is a file, not a folder"):
        check_output_file(tmp_path / "afile" / "x.npz", "--out")
    with pytest.raises(InputError, match="is a file, not a folder"):
        check_output_folder(tmp_path / "afile", "--figures")
    # nothing was created by the checks
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_folder_is_fsynced_after_the_rename(tmp_path, monkeypatch):
    calls = []
    real = files.fsync_dir
    monkeypatch.setattr(files, "fsync_dir",
                        lambda d: (calls.append((str(d), (tmp_path / "f").exists())), real(d)))
    atomic_write_bytes(tmp_path / "f", b"1")
    assert calls == [(str(tmp_path), True)]      # after the rename, on the right folder


def test_existing_mode_is_kept(tmp_path):
    path = tmp_path / "f"
    path.write_text("a")
    path.chmod(0o640)
    atomic_write_bytes(path, b"b")
    assert stat.S_IMODE(path.stat().st_mode) == 0o640 and path.read_bytes() == b"b"


def test_full_disk_leaves_old_file_and_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "f"
    path.write_bytes(b"old")

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space"):
        atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["f"]


def test_pipe_with_no_reader_is_refused_before_work(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"--json = '.*pipe': a named pipe that nothing reads"):
        check_output_file(fifo, "--json")


def test_checked_pipe_keeps_its_reader_until_written(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    for _ in range(200):                         # the check needs the reader in place
        try:
            check_output_file(fifo, "--out")
            break
        except InputError:
            threading.Event().wait(0.01)
    threading.Event().wait(0.2)                  # a probe that closed the pipe would end it
    assert reader.is_alive()
    atomic_write_bytes(fifo, b"record")
    reader.join(10)
    assert got == [b"record"]


def test_unchecked_pipe_with_no_reader_waits_a_bounded_time(tmp_path, monkeypatch):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    monkeypatch.setattr(files, "PIPE_WAIT_S", 0.2)
    with pytest.raises(OSError, match="nothing read for 0.2 s") as info:
        atomic_write_bytes(fifo, b"x")
    assert info.value.errno == errno.ENXIO


@pytest.mark.parametrize("path", ["", " ", "a\0b"])
def test_empty_or_nul_output_path_is_refused(path):
    with pytest.raises(InputError, match="--out = "):
        check_output_file(path, "--out")
    with pytest.raises(InputError, match="--out = "):
        check_output_folder(path, "--out")
