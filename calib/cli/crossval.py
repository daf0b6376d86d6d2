"""`trical crossval CELL.toml MEASUREMENTS`: k-fold hold-out validation of the identification
and the covariance-predicted accuracy map (no tracker needed)."""
from __future__ import annotations

import json
import sys

from calib.cli import add_report_option
from calib.errors import InputError


def configure(parser) -> None:
    parser.description = ("Identify from the measurements without each fold in turn and predict the held-out "
                          "ball positions (mm); with the full identification, the predicted TCP σ over the "
                          "target sphere and the workspace.")
    parser.add_argument("cell", metavar="CELL.toml")
    parser.add_argument("measurements", metavar="MEASUREMENTS", help="journal .jsonl or CSV")
    parser.add_argument("--holdout", metavar="JOURNAL",
                        help="a validation set on the balls (trical plan --validation --balls), never identified "
                             "from; hold-out records in MEASUREMENTS are used the same way")
    parser.add_argument("-k", type=int, default=5, help="number of folds (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the fold assignment and the map (default 0)")
    parser.add_argument("--params", metavar="SPEC", help="parameter set, as trical identify")
    parser.add_argument("--no-r", action="store_true", help="ignore the readings r")
    parser.add_argument("--drift", choices=("auto", "on", "off"), default="auto", help="as trical identify")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the summary")
    add_report_option(parser, "the accuracy map")
    parser.set_defaults(func=run)


def run(args) -> int:
    from calib.cell import load_cell
    from calib.crossval import accuracy_map, cross_validate, pooled_sigma, target_error_estimate, zero_uncertainty
    from calib.holdout import holdout_records, holdout_validation
    from calib.drift import is_reference
    from calib.identify import identify, parse_param_spec
    from calib.cli import load_measurements_warning, report_directory

    cell = load_cell(args.cell)
    report_dir = report_directory(args)
    if args.seed < 0:
        raise InputError(f"--seed must be ≥ 0, got {args.seed}")
    from calib.paramset import default_spec

    names = parse_param_spec(args.params, default_spec(cell.model))
    meas = load_measurements_warning(args.measurements, cell.model.joint_limits, "crossval")
    extra = load_measurements_warning(args.holdout, cell.model.joint_limits, "crossval") if args.holdout else None
    meas, held = holdout_records(meas, extra)
    drift = args.drift == "on" or (args.drift == "auto" and int(is_reference(meas.config).sum()) >= 2)
    cv = cross_validate(cell, meas, k=args.k, names=names, use_r=not args.no_r, drift=drift, seed=args.seed)
    full = identify(cell, meas, names=names, use_r=not args.no_r, drift=drift)
    amap = accuracy_map(cell, full, seed=args.seed)
    hv = None if held is None else holdout_validation(cell, full, held, use_r=not args.no_r)
    est = target_error_estimate(full, amap.target_q, pooled_sigma(cv, hv), zero_mm=zero_uncertainty(cell))
    if args.json:
        doc = {"crossval": cv.to_dict(), "predicted": amap.to_dict(), "target_estimate": est.to_dict(),
               "holdout": None if hv is None else hv.to_dict()}
        print(json.dumps(doc, indent=1, allow_nan=False))
    else:
        m = amap.to_dict()
        print(f"{cv.k}-fold hold-out: RMS {cv.rms_mm:.4f} mm, max {cv.to_dict()['max_mm']:.4f} mm "
              f"(training RMS {cv.training_rms_mm:.4f} mm, model share {cv.model_rms_mm:.4f} mm)")
        print(f"predicted TCP σ: target sphere RMS {m['target']['rms_mm']:.4f} mm, max {m['target']['max_mm']:.4f} mm; "
              f"workspace RMS {m['workspace']['rms_mm']:.4f} mm, max {m['workspace']['max_mm']:.4f} mm")
        if hv is not None:
            print(f"validation set on the balls ({hv.errors.shape[0]} records, never identified from): "
                  f"RMS {hv.rms_mm:.4f} mm, max {hv.max_mm:.4f} mm")
        print(f"estimated RMS TCP error over the target sphere: {est.rms_mm:.4f} mm (90 % interval "
              f"{est.low_mm:.4f}–{est.high_mm:.4f} mm; error level σ {est.sigma_mm:.4f} mm per coordinate "
              f"from the hold-out errors, device zero {est.zero_mm:.4f} mm RMS)")
    if report_dir is not None:
        from calib.app.crossval_report import write_crossval_report

        path = write_crossval_report(report_dir, cv, amap, meas, cell.ball_centroid, full.model, est, hv)
        print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0
