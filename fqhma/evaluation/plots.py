"""Figures of an evaluation: row-normalised confusion matrices (Fig. 8) and ROC curves (Fig. 9), as PNG."""
from __future__ import annotations

import math

import numpy as np

from fqhma.io import atomic_path

METHOD_NAMES = {"qnt": "QNT", "hmm": "HMM", "fhmm": "FHMM", "mhi": "MEI/MHI"}


# ----------------------------------------------------------------------------- figures
def _figure(n):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.6 * rows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    return plt, fig, axes.ravel()


def _save(plt, fig, path):
    fig.tight_layout()
    with atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def plot_confusions(path, matrices: dict, classes, title: str = "") -> None:
    """PNG of one row-normalised confusion matrix (rows actual, columns predicted) per method (Fig. 8)."""
    plt, fig, axes = _figure(len(matrices))
    for ax, (method, M) in zip(axes, matrices.items()):
        M = np.asarray(M, float)
        R = M / np.maximum(M.sum(axis=1, keepdims=True), 1)
        ax.imshow(R, vmin=0, vmax=1, cmap="Blues")
        for i in range(len(classes)):
            for j in range(len(classes)):
                ax.text(j, i, f"{100 * R[i, j]:.0f}", ha="center", va="center",
                        color="white" if R[i, j] > 0.5 else "black", fontsize=8)
        ax.set_xticks(range(len(classes)), classes, rotation=45, ha="right")
        ax.set_yticks(range(len(classes)), classes)
        ax.set_xlabel("predicted")
        ax.set_ylabel("actual")
        ax.set_title(f"{METHOD_NAMES.get(method, method)} (%)")
    if title:
        fig.suptitle(title)
    _save(plt, fig, path)


def plot_rocs(path, rocs: dict, title: str = "") -> None:
    """PNG of the ROC curves (``class -> (fpr, tpr, auc)``) of every method, one panel each (Fig. 9)."""
    plt, fig, axes = _figure(len(rocs))
    for ax, (method, roc) in zip(axes, rocs.items()):
        for c, (fpr, tpr, a) in roc.items():
            ax.plot(fpr, tpr, label=f"{c} (AUC {a:.3f})")
        ax.plot([0, 1], [0, 1], ":", color="gray")
        ax.set_xlabel("false positive fraction")
        ax.set_ylabel("true positive fraction")
        ax.set_title(METHOD_NAMES.get(method, method))
        ax.legend(fontsize=7, loc="lower right")
    if title:
        fig.suptitle(title)
    _save(plt, fig, path)
