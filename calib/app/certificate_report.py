"""The calibration certificate as Markdown with PNG plots and as one self-contained HTML page
(the same content; images embedded as data: URIs), from `calib.certificate.Certificate`."""
from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path

import numpy as np

from calib.app.crossval_report import MAP_PNG, plot_accuracy_map
from calib.app.repeatability_report import L_PNG, SCATTER_PNG, WHAT_IS_MEASURED, plot_l, plot_scatter
from calib.app.report import markdown_table, save_figure
from calib.certificate import Certificate
from calib.errors import InputError
from calib.files import write_text_atomic
from calib.identify import display_label, _display

MD_NAME = "certificate.md"
HTML_NAME = "certificate.html"


def _holdout_blocks(cert) -> list:
    """The validation set on the balls (never identified from), when the certificate has one."""
    hv = cert.holdout
    if hv is None:
        return [("p", "No separate validation set on the balls (trical plan --validation --balls).")]
    d = hv.to_dict()
    return [("p", f"Validation set on the balls, never identified from: {d['n']} records, RMS {hv.rms_mm:.4f} mm, "
                  f"max {hv.max_mm:.4f} mm."),
            ("table", ["ball", "n", "RMS (mm)", "max (mm)"],
             [(b, v["n"], f"{v['rms_mm']:.4f}", f"{v['max_mm']:.4f}") for b, v in d["per_ball"].items()])]


def _sections(cert: Certificate, meas, centroid) -> list[tuple[str, list[tuple]]]:
    """(title, blocks); a block is ("p", text), ("table", header, rows) or ("img", name, fig, caption)."""
    res = cert.identification
    secs = []
    secs.append(("Robot, controller and cell", [
        ("table", ["item", "value"], cert.identity + [("Cell file", cert.cell_source),
                                                      ("Measurements", str(res.fit.get("source", "—")))])]))
    secs.append(("Verdict", [
        ("p", f"**{cert.verdict}** against the cell's thresholds ([certificate] max_error, max_rp, max_drift)."),
        ("table", ["check", "value (mm)", "limit (mm)", "result"],
         [(c.what, "—" if c.value is None else f"{c.value:.4f}", f"{c.limit:g}", c.status) for c in cert.checks])]))
    secs.append(("Identified parameters", [
        ("p", f"{len(res.names)} parameters from {res.fit['n_measurements']} measurements; σ one standard deviation."),
        ("table", ["parameter", "nominal", "identified", "σ"],
         [(display_label(n), f"{_display(n, res.nominal.get(n, float('nan'))):.4f}",
           f"{_display(n, res.parameters[n]):.4f}", f"{_display(n, res.std[n]):.5f}") for n in res.names])]))
    per_ball = res.fit["per_ball"]
    secs.append(("Residuals per ball", [
        ("table", ["ball", "n", "RMS (mm)", "max (mm)"],
         [(b, st["n"], f"{st['rms_mm']:.4f}", f"{st['max_mm']:.4f}") for b, st in per_ball.items()]),
        ("p", f"All: RMS {res.fit['rms_mm']:.4f} mm, max {res.fit['max_mm']:.4f} mm, σ per coordinate "
              f"{res.fit['sigma_mm']:.4f} mm.")]))
    cv = cert.crossval
    dist = np.linalg.norm(cv.errors, axis=1)
    secs.append(("Hold-out errors", [
        ("p", f"{cv.k}-fold cross-validation: every measurement predicted by the model identified without it. "
              f"RMS {cv.rms_mm:.4f} mm (training {cv.training_rms_mm:.4f} mm; model share {cv.model_rms_mm:.4f} mm)."),
        ("table", ["ball", "n", "RMS (mm)", "max (mm)"],
         [(b, int((meas.ball == b).sum()), f"{np.sqrt(np.mean(dist[meas.ball == b] ** 2)):.4f}",
           f"{dist[meas.ball == b].max():.4f}") for b in sorted(set(meas.ball.tolist()))]),
        *_holdout_blocks(cert)]))
    m = cert.accuracy.to_dict()
    est = cert.target_estimate
    secs.append(("Predicted accuracy", [
        ("p", f"Estimated RMS TCP error over the target sphere: {est.rms_mm:.4f} mm ({est.level:.0%} interval of "
              f"the realised error {est.low_mm:.4f}–{est.high_mm:.4f} mm): the parameter covariance at the error "
              f"level σ {est.sigma_mm:.4f} mm per coordinate of the hold-out errors, with the device zero point's "
              f"uncertainty {est.zero_mm:.4f} mm (RMS length, type B: the zero-setting on the calibrator). Without a reference "
              f"instrument nothing tells where in the interval this calibration lies."),
        ("table", ["region", "n", "RMS σ (mm)", "median (mm)", "max (mm)"],
         [(k, m[k]["n"], f"{m[k]['rms_mm']:.4f}", f"{m[k]['median_mm']:.4f}", f"{m[k]['max_mm']:.4f}")
          for k in ("target", "workspace")]),
        ("img", MAP_PNG, plot_accuracy_map(cert.accuracy, cv, meas, centroid, res.model),
         "Predicted TCP σ (parameter covariance) against the distance from the balls' centroid; hold-out errors")]))
    rep = cert.repeatability
    if rep is None:
        blocks = [("p", "Not measured: no repeatability journal (trical plan --repeatability, TriCalRepeat).")]
    else:
        blocks = [("table", ["pose", "dir", "ball", "n", "l̄ (mm)", "S_l (mm)", "RP (mm)", "drift (mm)"],
                   [(p.pose, p.direction, p.ball, p.n, f"{p.l_mean:.5f}", f"{p.s_l:.5f}", f"{p.rp:.5f}",
                     f"{p.drift_mm:.5f}") for p in rep.poses]),
                  ("p", f"Largest RP {rep.rp_max:.5f} mm (ISO 9283 §7.2.2)." + "".join(
                      f" Pose {k}: vAP {v:.5f} mm." for k, v in sorted(rep.multidirectional.items()))),
                  ("img", SCATTER_PNG, plot_scatter(rep), "Deviation from the barycentre per pose; dashed: RP"),
                  ("img", L_PNG, plot_l(rep), "l_j over the cycles"),
                  ("p", WHAT_IS_MEASURED)]
    secs.append(("Repeatability", blocks))
    d = cert.drift
    if d is None:
        blocks = [("p", "Not modelled: the measurements hold no reference re-probes ([plan] reference_every).")]
    else:
        blocks = [("table", ["axis of {W}", "drift over the campaign (mm)", "σ (mm)"],
                   [(ax, f"{v:+.4f}", f"{e:.4f}") for ax, v, e in zip("xyz", d["mm"], d["std_mm"])]),
                  ("p", f"|drift| {d['norm_mm']:.4f} mm, identified as a time-linear TCP offset.")]
    secs.append(("Drift", blocks))
    val = cert.validation
    if val is None:
        blocks = [("p", "No tracker validation (trical validate) was given.")]
    else:
        st = val["statistics"]
        rows = [(f"{g} {w}", st[g][w]["n"], *(f"{st[g][w][s]:.4f}" if st[g][w][s] is not None else "—"
                                              for s in ("mean", "max", "std", "median")))
                for g in ("target", "whole") for w in ("before", "after")]
        blocks = [("table", ["set", "n", "mean (mm)", "max (mm)", "std (mm)", "median (mm)"], rows)]
        if val.get("after_worse_than_before"):
            blocks.append(("p", "**Warning**: after calibration worse than before in "
                                + ", ".join(val["after_worse_than_before"]) + "."))
    secs.append(("Tracker validation", blocks))
    return secs


def _md_inline(text: str) -> str:
    return text


def _html_inline(text: str) -> str:
    out, bold = [], False
    for i, part in enumerate(html.escape(text).split("**")):
        if i:
            bold = not bold
            out.append("<strong>" if bold else "</strong>")
        out.append(part)
    if bold:
        out.append("</strong>")
    return "".join(out)


def write_certificate(directory: str | Path, cert: Certificate, meas, centroid,
                      created: _dt.datetime | None = None) -> tuple[Path, Path]:
    """DIR/certificate.md (+ PNGs) and DIR/certificate.html (images embedded)."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise InputError(f"{directory}: exists and is not a directory")
    directory.mkdir(parents=True, exist_ok=True)
    created = created or _dt.datetime.now(_dt.timezone.utc)
    title = "TriCal calibration certificate"
    stamp = f"Written {created.strftime('%Y-%m-%d %H:%M UTC')} by TriCal. Verdict: **{cert.verdict}**."
    md = [f"# {title}", stamp]
    body = [f"<h1>{html.escape(title)}</h1>", f"<p>{_html_inline(stamp)}</p>"]
    for heading, blocks in _sections(cert, meas, centroid):
        md.append(f"## {heading}")
        body.append(f"<h2>{html.escape(heading)}</h2>")
        for block in blocks:
            if block[0] == "p":
                md.append(_md_inline(block[1]))
                body.append(f"<p>{_html_inline(block[1])}</p>")
            elif block[0] == "table":
                header, rows = block[1], [[str(c) for c in r] for r in block[2]]
                md.append(markdown_table(header, rows))
                body.append("<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
                            + "</tr></thead><tbody>" + "".join(
                                "<tr>" + "".join(f"<td>{_html_inline(c)}</td>" for c in r) + "</tr>" for r in rows)
                            + "</tbody></table>")
            else:
                _, name, fig, caption = block
                path = directory / name
                save_figure(fig, path)
                data = base64.b64encode(path.read_bytes()).decode("ascii")
                md.append(f"![{caption}]({name})\n\n*{caption}*")
                body.append(f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(caption)}">'
                            f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>body{{font-family:sans-serif;max-width:60em;margin:auto}}"
            "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;text-align:right}"
            "img{max-width:100%}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
    md_path, html_path = directory / MD_NAME, directory / HTML_NAME
    write_text_atomic(html_path, page)
    write_text_atomic(md_path, "\n\n".join(md) + "\n")
    return md_path, html_path
