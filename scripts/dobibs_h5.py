"""Compatibility shim: the readers and script helpers now live in the `dobibs` package
(python/dobibs, docs/guide.md). New code should `import dobibs` instead."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
from dobibs import *  # noqa: E402,F401,F403
from dobibs.scripting import *  # noqa: E402,F401,F403
from dobibs.sweep import SUMMARY_FORMAT, Sweep as Summary  # noqa: E402,F401
from dobibs.trace import TRACE_FORMAT, load_trace as read_trace  # noqa: E402,F401
