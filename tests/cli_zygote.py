"""A zygote for CLI tests that need a process per invocation (tests/test_cli_bad_input.py).

Run as ``python tests/cli_zygote.py``: it imports ``adeptsim.cli`` once, then for each request
(one JSON line on stdin: ``{"cwd", "args", "out", "err"}``) forks a child process that changes
to ``cwd``, sends its stdout and stderr to the files ``out`` and ``err``, and runs the console
script's entry point ``adeptsim.cli.main`` with ``args`` as a fresh process would; the exit
code comes back as one JSON line.  Each invocation is a separate process (no state is shared
between invocations), without paying the interpreter start-up and the imports every time; the
start-up itself is tested with real subprocesses.
"""

from __future__ import annotations

import json
import os
import sys
import traceback


def _child(req: dict) -> int:
    os.chdir(req["cwd"])
    for fd, name in ((1, req["out"]), (2, req["err"])):
        f = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(f, fd)
        os.close(f)
    os.environ.update(req.get("env", {}))
    sys.argv = ["adeptsim", *req["args"]]
    from adeptsim.cli import main

    try:
        main()
        return 0
    except SystemExit as exc:
        code = exc.code
        if code is None:
            return 0
        if isinstance(code, int):
            return code
        print(code, file=sys.stderr)
        return 1
    except BaseException:  # what the interpreter would print for an uncaught exception
        traceback.print_exc()
        return 1


def serve() -> None:
    # imported once, inherited by every child: the CLI, the case schema, the stages and what
    # they import (numpy, scipy.linalg, h5py, pydantic); what a command imports beyond these it
    # still imports itself, in its own process
    import adeptsim.cli  # noqa: F401
    import adeptsim.report.collect  # noqa: F401
    import adeptsim.spec  # noqa: F401
    from adeptsim.stages.registry import load_all

    load_all()

    for line in sys.stdin:
        req = json.loads(line)
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                code = _child(req)
            finally:
                try:
                    sys.stdout.flush()
                    sys.stderr.flush()
                finally:
                    os._exit(code)
        _, status = os.waitpid(pid, 0)
        sys.stdout.write(json.dumps({"code": os.waitstatus_to_exitcode(status)}) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    serve()
