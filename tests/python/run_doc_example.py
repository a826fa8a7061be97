"""Runs the Python example of docs/transport.md exactly as written, headless: matplotlib's Agg
backend, and plt.pause() replaced by a hook that, at the `frames`-th call, saves the figure as a
PNG and stops the example with KeyboardInterrupt (what Ctrl-C does to it). Used by
test_doc_example.py, and by hand against the demo daemon:

    run_doc_example.py OUT.png [frames]
"""

import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DOC = os.path.join(HERE, "..", "..", "docs", "transport.md")


def example_code():
    with open(DOC) as f:
        text = f.read()
    match = re.search(r"<!-- python-example:[^>]*-->\n```python\n(.*?)```", text, re.S)
    if not match:
        sys.exit("run_doc_example: no python-example block in " + DOC)
    return match.group(1)


def main():
    out = sys.argv[1]
    frames = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    calls = [0]

    def pause(interval):
        calls[0] += 1
        plt.gcf().canvas.draw()
        if calls[0] >= frames:
            plt.gcf().savefig(out)
            raise KeyboardInterrupt

    plt.pause = pause
    try:
        exec(compile(example_code(), DOC + " (python-example)", "exec"), {"__name__": "__main__"})
    except KeyboardInterrupt:
        pass
    if calls[0] < frames:
        sys.exit("run_doc_example: the example ended after %d frames" % calls[0])
    print("saved %s after %d frames" % (out, calls[0]))


if __name__ == "__main__":
    main()
