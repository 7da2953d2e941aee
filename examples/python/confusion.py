#!/usr/bin/env python3
"""Simulate protocol wakes, classify them, and plot the confusion matrix.

Draws ``--per-regime`` wakes of each label (vK, rvK, E1, O1, O2) from the field envelope with
``lateral_line.dataset``, classifies them against the embedded field library, and writes the
confusion matrix (rows: true label, columns: answer, with "unknown") as a PNG, headless
(matplotlib's Agg backend). Prints the PNG's path and the accuracy.

Run (after ``pip install ./python``)::

    python3 examples/python/confusion.py [--out DIR] [--per-regime N] [--seed S]
"""

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import lateral_line as ll  # noqa: E402

LABELS = ["vK", "rvK", "E1", "O1", "O2"]
ANSWERS = LABELS + ["unknown"]


def main() -> None:
    ap = argparse.ArgumentParser(description="Confusion matrix of simulated wakes")
    ap.add_argument("--out", type=Path, help="directory of the PNG (default: a new temp dir)")
    ap.add_argument("--per-regime", type=int, default=20, help="wakes per label (default 20)")
    ap.add_argument("--seed", type=int, default=7, help="seed of the draws (default 7)")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="lateral-line-"))

    signals, labels, _ = ll.dataset(envelope="field", per_regime=args.per_regime, seed=args.seed)
    records = ll.classify(signals, library=ll.Library.default())
    answers = [r.label for r in records]

    matrix = np.zeros((len(LABELS), len(ANSWERS)), dtype=int)
    for truth, answer in zip(labels, answers):
        matrix[LABELS.index(truth), ANSWERS.index(answer)] += 1
    accuracy = np.trace(matrix[:, : len(LABELS)]) / len(labels)

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.imshow(matrix, cmap="Blues")
    for (i, j), n in np.ndenumerate(matrix):
        ax.text(j, i, str(n), ha="center", va="center",
                color="white" if n > matrix.max() / 2 else "black")
    ax.set_xticks(range(len(ANSWERS)), ANSWERS)
    ax.set_yticks(range(len(LABELS)), LABELS)
    ax.set_xlabel("classifier answer")
    ax.set_ylabel("true wake")
    ax.set_title(f"Field envelope, {len(labels)} wakes: accuracy {accuracy:.0%}")
    fig.tight_layout()
    png = out / "confusion.png"
    fig.savefig(png, dpi=100)
    print(f"wrote {png} (accuracy {accuracy:.3f} over {len(labels)} wakes)")


if __name__ == "__main__":
    main()
