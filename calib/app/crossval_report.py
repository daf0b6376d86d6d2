"""The hold-out report: k-fold errors per ball and the predicted accuracy map (PNG + Markdown)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from calib.app.report import Section, markdown_table, new_figure, write_report
from calib.crossval import AccuracyMap, CrossValidation
from calib.measurements import Measurements

MAP_PNG = "accuracy_map.png"


def plot_accuracy_map(amap: AccuracyMap, cv: CrossValidation | None = None, meas: Measurements | None = None,
                      centroid: np.ndarray | None = None, model=None) -> Figure:
    """Predicted TCP σ vs distance from the balls' centroid, target sphere and workspace; the
    hold-out errors at their configurations' distance when given."""
    fig = new_figure()
    ax = fig.add_subplot()
    ax.scatter(amap.workspace_distance, amap.workspace_sigma * 1000, s=8, color="tab:grey", alpha=0.6,
               label="predicted σ, workspace")
    ax.scatter(amap.target_distance, amap.target_sigma * 1000, s=10, color="tab:blue", label="predicted σ, target sphere")
    if cv is not None and meas is not None and centroid is not None and model is not None:
        from calib.model import tcp

        d = np.linalg.norm(tcp(model, meas.q) - centroid, axis=1)
        ax.scatter(d, np.linalg.norm(cv.errors, axis=1) * 1000, s=14, marker="x", color="tab:red",
                   label=f"{cv.k}-fold hold-out error (balls)")
    ax.set_xlabel("distance of the TCP from the balls' centroid (mm)")
    ax.set_ylabel("µm")
    ax.set_title("Predicted accuracy (parameter covariance) and hold-out errors")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def estimate_markdown(est, hv=None) -> str:
    """The target-sphere estimate (calib.crossval.TargetEstimate) and the validation set's errors."""
    parts = []
    if hv is not None:
        d = hv.to_dict()
        parts.append(f"Validation set on the balls ({d['n']} records, `trical plan --validation --balls`, never "
                     f"identified from): RMS **{hv.rms_mm:.4f} mm**, max {hv.max_mm:.4f} mm.")
        parts.append(markdown_table(["ball", "n", "RMS (mm)", "max (mm)"],
                                    [[b, v["n"], f"{v['rms_mm']:.4f}", f"{v['max_mm']:.4f}"]
                                     for b, v in d["per_ball"].items()]))
    parts.append(f"Estimated RMS TCP error over the target sphere: **{est.rms_mm:.4f} mm** "
                 f"({est.level:.0%} interval of the realised error {est.low_mm:.4f}–{est.high_mm:.4f} mm): the "
                 f"parameter covariance at the error level σ = {est.sigma_mm:.4f} mm per coordinate that the "
                 f"hold-out errors show and the device zero point's uncertainty {est.zero_mm:.4f} mm (RMS length), over "
                 f"{est.n} configurations. Without a reference instrument nothing "
                 f"tells where in the interval this calibration lies (docs/validation.md).")
    return "\n\n".join(parts)


def crossval_markdown(cv: CrossValidation, amap: AccuracyMap, meas: Measurements) -> str:
    dist = np.linalg.norm(cv.errors, axis=1)
    rows = []
    for b in sorted(set(meas.ball.tolist())):
        sel = meas.ball == b
        if sel.any():
            rows.append([b, int(sel.sum()), f"{np.sqrt(np.mean(dist[sel] ** 2)):.4f}", f"{dist[sel].max():.4f}"])
    m = amap.to_dict()
    return "\n\n".join([
        f"{cv.k}-fold cross-validation: every measurement predicted by the model identified without its fold.",
        markdown_table(["ball", "n", "hold-out RMS (mm)", "max (mm)"], rows),
        f"Hold-out RMS **{cv.rms_mm:.4f} mm** (training residual RMS {cv.training_rms_mm:.4f} mm; "
        f"the model's share estimated {cv.model_rms_mm:.4f} mm).",
        markdown_table(["predicted TCP σ", "n", "RMS (mm)", "median (mm)", "max (mm)"],
                       [[k, m[k]["n"], f"{m[k]['rms_mm']:.4f}", f"{m[k]['median_mm']:.4f}", f"{m[k]['max_mm']:.4f}"]
                        for k in ("target", "workspace")]),
    ])


def crossval_sections(cv, amap, meas, centroid, model, prefix: str = "", est=None, hv=None) -> list[Section]:
    body = crossval_markdown(cv, amap, meas)
    if est is not None:
        body += "\n\n" + estimate_markdown(est, hv)
    return [Section("Hold-out validation and predicted accuracy", body,
                    [(prefix + MAP_PNG, plot_accuracy_map(amap, cv, meas, centroid, model),
                      "predicted TCP σ over the target sphere and the workspace, hold-out errors")])]


def write_crossval_report(directory: str | Path, cv, amap, meas, centroid, model, est=None, hv=None) -> Path:
    return write_report(directory, None, crossval_sections(cv, amap, meas, centroid, model, est=est, hv=hv),
                        title="TriCal hold-out validation", intro=f"Measurements: `{meas.source}`.")
