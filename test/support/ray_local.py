# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
A throw-away local Ray cluster on loopback, in a network namespace of its own when possible.

`python ray_local.py CPUS CMD ...` starts Ray (ray.init on 127.0.0.1, no dashboard, CPUS
workers, a fresh temporary directory), runs CMD with `{address}` in its arguments replaced by
the cluster's address, passes CMD's output and exit status on (with a last stderr line
`ray_local: command took S s`), and shuts Ray down. `run(...)`
does that in a child process, under `unshare -n` (or `unshare -rn` unprivileged) unless this
process already sees loopback only, so that Ray never has another address to use.
"""
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time
from typing import Sequence


def loopback_only() -> bool:
    """Return whether this network namespace has no interface but lo (/proc/net/dev)."""
    lines = Path('/proc/net/dev').read_text().splitlines()[2:]
    return {line.split(':')[0].strip() for line in lines} <= {'lo'}


def isolated(cmd: Sequence[str]) -> list:
    """Return `cmd` wrapped to run in a new network namespace with lo up (if needed and can)."""
    if loopback_only():
        return list(cmd)
    inner = 'ip link set lo up && exec "$@"'
    for flags in (['-n'], ['-rn']):
        probe = subprocess.run(['unshare', *flags, 'true'], capture_output=True)
        if probe.returncode == 0:
            return ['unshare', *flags, 'sh', '-c', inner, 'sh', *cmd]
    return list(cmd)  # no namespace to be had: Ray is still told to use 127.0.0.1 only


def run(cpus: int, cmd: Sequence[str], timeout: float = 600.0) -> subprocess.CompletedProcess:
    """Run `cmd` against a fresh local Ray cluster of `cpus` workers; return the result."""
    return subprocess.run(isolated([sys.executable, __file__, str(cpus), *cmd]),
                          capture_output=True, text=True, timeout=timeout)


def main(argv: Sequence[str]) -> int:
    """Start Ray, run the command, stop Ray; return the command's exit status."""
    import ray
    cpus, cmd = int(argv[0]), list(argv[1:])
    temp = tempfile.mkdtemp(prefix='ray', dir='/tmp')  # short: Ray's socket paths are limited
    try:
        ray.init(_node_ip_address='127.0.0.1', include_dashboard=False, num_cpus=cpus,
                 _temp_dir=temp, logging_level='ERROR', log_to_driver=False)
        address = ray.get_runtime_context().gcs_address
        assert address.startswith('127.0.0.1:'), address
        start = time.perf_counter()
        done = subprocess.run([a.replace('{address}', address) for a in cmd],
                              capture_output=True, text=True, env=dict(os.environ))
        print(f'ray_local: command took {time.perf_counter() - start:.3f} s', file=sys.stderr)
        sys.stdout.write(done.stdout)
        sys.stderr.write(done.stderr)
        return done.returncode
    finally:
        ray.shutdown()
        shutil.rmtree(temp, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
