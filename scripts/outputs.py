"""The output-file rule of sph and sph-bench (README "Robustness"), for the report scripts.

- An output folder is created when missing.
- A path is followed through its symlinks to what it names.
- A character device or a FIFO is written straight through.
- Anything else is a regular file (or a new name), replaced atomically: written to a temporary
  file with a short name in the same folder, fsync'd, renamed onto the target, the folder fsync'd;
  on any failure the temporary file goes and an earlier file stays as it was. A replaced file keeps
  its permissions; a new one gets 0666 less the umask.
"""

import os
import stat
import tempfile


class OutputError(Exception):
    """An output that cannot be written (the message names it)."""


def prepare_folder(path):
    """Creates the output folder `path` if missing; raises OutputError when it cannot be written."""
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot create the output folder '{path}': {e.strerror}") from None
    if not os.path.isdir(path):
        raise OutputError(f"the output folder '{path}' is not a folder")
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"the output folder '{path}' is not writable")
    return path


def _target(path):
    """What `path` names after its symlinks, and whether that is a stream (device, FIFO)."""
    real = os.path.realpath(path)
    try:
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        return real, False
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return real, True
    if stat.S_ISDIR(mode):
        raise OutputError(f"cannot write '{path}': it is a folder")
    return real, False


def _new_file_mode():
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_with(path, writer, suffix=""):
    """Writes `path` by the rule above; `writer(tmp_path)` writes the file at the name it is given
    (a figure's savefig needs a name; `suffix` keeps the extension matplotlib reads the format from)."""
    target, is_stream = _target(path)
    if is_stream:
        writer(target)
        return
    folder = os.path.dirname(target) or "."
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".sph-tmp-", suffix=suffix)
    try:
        os.close(fd)
        writer(tmp)
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except FileNotFoundError:
            mode = _new_file_mode()
        os.chmod(tmp, mode)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
        tmp = None
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        except OSError:
            pass  # a file system that cannot sync a folder
        finally:
            os.close(dfd)
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text):
    def writer(name):
        with open(name, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
    write_with(path, writer, suffix=os.path.splitext(path)[1])


def save_figure(fig, path, **savefig_args):
    write_with(path, lambda name: fig.savefig(name, format=os.path.splitext(path)[1].lstrip(".") or "png",
                                              **savefig_args), suffix=os.path.splitext(path)[1])
