# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
A path that a parameter names is read with bounds, and nothing of a foreign file is echoed.

Each refusal is checked through ``ModelParameters.from_yaml`` (what the node and the bag tools
call), directly and through a symbolic link, and the message must quote nothing of the file.
"""
import os
import threading

from invdyn_ros.description.parameters import ModelParameters
from invdyn_ros.description.safe_file import MAX_BYTES, read_bounded
from invdyn_ros.errors import ParametersError
import pytest

SECRET = 'root:$6$s3cr3tHash$abc:20228:0:99999:7:::\nbackup:*:20228:0:99999:7:::\n'
GOOD = 'invdyn_model_parameters: 1\nrobot: arm7\njoints: {}\n'


def refusal(path) -> str:
    """Return the message of the ParametersError that reading ``path`` raises."""
    with pytest.raises(ParametersError) as err:
        ModelParameters.from_yaml(path)
    return str(err.value)


def fifo(tmp_path):
    """Return a FIFO with no writer (opening it for reading would block without O_NONBLOCK)."""
    path = tmp_path / 'fifo'
    os.mkfifo(path)
    return path


def big(tmp_path):
    """Return a sparse 100 MB file."""
    path = tmp_path / 'big.yaml'
    with open(path, 'wb') as f:
        f.truncate(100 * 1_000_000)
    return path


def shadow(tmp_path):
    """Return a file of /etc/shadow's shape."""
    path = tmp_path / 'shadow'
    path.write_text(SECRET)
    return path


CASES = [
    (lambda tmp: '/dev/zero', 'not a regular file (a character device)'),
    (fifo, 'not a regular file (a FIFO)'),
    (big, f'100000000 bytes, more than the {MAX_BYTES} read at most'),
    (shadow, 'not a model-parameters file'),
    (lambda tmp: '/proc/self/environ', 'a kernel pseudo-file (proc)'),
    (lambda tmp: tmp, 'not a regular file (a directory)'),
]


@pytest.mark.parametrize('through_link', [False, True], ids=['path', 'symlink'])
@pytest.mark.parametrize('make, message', CASES, ids=[c[1].split(' (')[0][:24] for c in CASES])
def test_refused_without_reading_or_quoting(tmp_path, make, message, through_link):
    target = make(tmp_path)
    path = target
    if through_link:
        path = tmp_path / 'link.yaml'
        path.symlink_to(target)
    done = []
    reader = threading.Thread(target=lambda: done.append(refusal(path)), daemon=True)
    reader.start()
    reader.join(timeout=10.0)   # a blocking open of the FIFO would hang here
    assert done, f'reading {path} did not return'
    text = done[0]
    assert text.startswith(f'{path}: refused: ') and message in text, text
    said = text[len(str(path)):]   # the path is the caller's own; the rest must not quote
    for secret in ('s3cr3t', 'root', 'backup', '20228'):
        assert secret not in said


def test_allowed_dirs_hold_the_resolved_path(tmp_path):
    inside, outside = tmp_path / 'params', tmp_path / 'elsewhere'
    inside.mkdir()
    outside.mkdir()
    (outside / 'p.yaml').write_text(GOOD)
    (inside / 'p.yaml').write_text(GOOD)
    (inside / 'escape.yaml').symlink_to(outside / 'p.yaml')
    assert ModelParameters.from_yaml(inside / 'p.yaml', allowed_dirs=[inside]).robot == 'arm7'
    for path in (outside / 'p.yaml', inside / 'escape.yaml', inside / '..' / 'elsewhere/p.yaml'):
        with pytest.raises(ParametersError, match='not inside an allowed directory'):
            ModelParameters.from_yaml(path, allowed_dirs=[inside])


def test_the_cap_is_checked_before_reading(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_bytes(b'x' * 101)
    assert read_bounded(path, max_bytes=101) == b'x' * 101
    with pytest.raises(ParametersError, match='101 bytes, more than the 100 read at most'):
        read_bounded(path, max_bytes=100)


def test_not_utf8_quotes_no_byte(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_bytes(b'invdyn_model_parameters: 1\nrobot: \xfe\xff\n')
    text = refusal(path)
    assert text == f'{path}: refused: not UTF-8 text'


def test_a_marker_line_alone_does_not_make_a_file_quotable(tmp_path):
    """A file with the marker line that is not a parameters mapping is still quoted nowhere."""
    path = tmp_path / 'notes.txt'
    path.write_text(SECRET + 'invdyn_model_parameters: 1\n  - ' + SECRET)
    assert 'not valid YAML at line' in refusal(path)
    listing = tmp_path / 'list.yaml'
    listing.write_text('- ' + SECRET.splitlines()[0] + '\n- invdyn_model_parameters: 1\n')
    for path in (tmp_path / 'notes.txt', listing):
        said = refusal(path)[len(str(path)):]
        for secret in ('s3cr3t', 'root', 'backup', '20228'):
            assert secret not in said, said


def test_a_byte_order_mark_is_allowed(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_bytes(b'\xef\xbb\xbf' + GOOD.encode())
    assert ModelParameters.from_yaml(path).robot == 'arm7'
