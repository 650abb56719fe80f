# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Child processes of the console scripts: their environment, their command, their stop.

For whatever starts invdyn's executables as children (``make sim``'s loop, the demo, the bag
makers, the tests): loopback DDS discovery on a domain of the caller's, unbuffered output, the
script of this interpreter's venv (or ``python -m`` of its module where it is not installed),
SIGINT then a kill. No rclpy.
"""
import os
from pathlib import Path
import signal
import subprocess
import sys
from typing import Any, Dict, List, Optional, Tuple

CONSOLE_MODULES = {
    'invdyn_node': 'invdyn_ros.node.start',
    'invdyn_check': 'invdyn_ros.cli.check',
    'invdyn_play': 'invdyn_ros.cli.play',
    'invdyn_record': 'invdyn_ros.cli.record',
    'invdyn_identify': 'invdyn_ros.cli.identify',
    'invdyn_excite': 'invdyn_ros.cli.excite',
    'invdyn_sim': 'invdyn_ros.sim.node',
}
"""Each console script's module, run with ``python -m`` where the script is not installed."""
VENV_BIN = Path(sys.executable).parent
"""Where this interpreter's console scripts are installed."""


def ros_env(domain_id: Optional[int] = None, **extra: str) -> Dict[str, str]:
    """Return the environment of a child rclpy process: loopback discovery, unbuffered output."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    env.update(extra)
    return env


def console(name: str) -> List[str]:
    """Return the command of console script ``name`` of this interpreter's venv, or its module."""
    script = VENV_BIN / name
    if script.exists():
        return [str(script)]
    return [sys.executable, '-m', CONSOLE_MODULES[name]]


def stop(proc: 'Optional[subprocess.Popen[Any]]', what: str,
         timeout: float = 20.0) -> Optional[int]:
    """SIGINT ``proc`` and wait; kill it, saying so on stderr, if it outlives ``timeout`` [s]."""
    if proc is None:
        return None
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        print(f'{what} did not stop on SIGINT within {timeout:g} s: killed', file=sys.stderr)
        return proc.wait()


def finish(proc: 'subprocess.Popen[str]', timeout: float = 60.0,
           interrupt: bool = False) -> Tuple[int, str, Optional[str]]:
    """
    Wait for a child process (after SIGINT if ``interrupt``); return (status, stdout, stderr).

    stderr is None when the child's stderr went to its stdout. A child still running after
    ``timeout`` seconds is killed and AssertionError carries its output.
    """
    if interrupt and proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f'{proc.args!r} did not finish:\n{err or out}')
    return proc.returncode, out, err
