"""Reading an input file whole, safely: a regular file of bounded size, every problem one SceneError line."""

from __future__ import annotations

import errno
import os
import stat

from ..errors import SceneError


def read_capped(path: str | os.PathLike[str], name: str, what: str, limit: int, head: int | None = None) -> bytes:
    """The bytes of the regular file `path` (shown as `name`), at most `limit` of them; `what` ("scene",
    "mesh") names the kind of file in the messages. With `head`, the same checks but only the first `head`
    bytes (a file a library decodes itself: its magic number).

    O_NONBLOCK makes opening a FIFO return at once (a plain open() would wait for a writer); the fstat
    check then refuses FIFOs, devices (/dev/zero would never end) and sockets, and the read stops past
    the limit even if the file grows while it is read.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise SceneError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise SceneError(f"{name}: is a directory, not a {what} file") from None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise SceneError(f"{name}: cannot read: a loop of symbolic links") from None
        raise SceneError(f"{name}: cannot read: {e.strerror or e}") from None
    except ValueError:  # a NUL byte in the name
        raise SceneError(f"{name}: not a valid file name") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise SceneError(f"{name}: is a directory, not a {what} file")
        if not stat.S_ISREG(st.st_mode):
            raise SceneError(f"{name}: not a regular file (a pipe, device or socket cannot be a {what})")
        if st.st_size > limit:
            raise SceneError(f"{name}: too large for a {what} file ({st.st_size} bytes, at most {limit})")
        if head is not None:
            return os.read(fd, head)
        chunks, total = [], 0
        while chunk := os.read(fd, min(16 << 20, limit + 1 - total)):
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise SceneError(f"{name}: too large for a {what} file (more than {limit} bytes)")
        return b"".join(chunks)
    except OSError as e:
        raise SceneError(f"{name}: cannot read: {e.strerror or e}") from None
    finally:
        os.close(fd)
