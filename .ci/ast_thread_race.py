"""Why .ci/schemathesis.sh runs one Schemathesis worker on CPython 3.11.

CPython 3.11 keeps the AST constructor's recursion depth in interpreter-wide state
(CPython gh-106905). Two threads that run ast.parse while a garbage collection switches
threads in the middle corrupt each other's count and one of them gets
"SystemError: AST constructor recursion depth mismatch". Hypothesis parses a lambda's whole
module to describe `.filter(lambda ...)`, and Schemathesis workers are threads.

    python3 .ci/ast_thread_race.py FILE.py THREADS

prints how many SystemErrors THREADS threads got parsing FILE.py 40 times each
(on 3.11.7: 1 thread 0, 2 threads >= 1 in most runs; 3.12.1 and 3.13.0: 0).
"""
import ast
import sys
import threading
import time

SOURCE = open(sys.argv[1]).read()
ERRORS = []


class Cycle:
    """Cyclic garbage whose finaliser yields the GIL: collections switch threads."""

    def __init__(self):
        self.me = self

    def __del__(self):
        time.sleep(0)


def parse_repeatedly():
    for _ in range(40):
        for _ in range(200):
            Cycle()
        try:
            ast.parse(SOURCE)
        except SystemError as e:
            ERRORS.append(str(e))


threads = [threading.Thread(target=parse_repeatedly) for _ in range(int(sys.argv[2]))]
for t in threads:
    t.start()
for t in threads:
    t.join()
print(sys.version.split()[0], "threads", len(threads), "SystemErrors", len(ERRORS), ERRORS[:1])
