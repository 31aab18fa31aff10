"""Recognise your own footage with the pipeline's templates (not a DVC stage: a command on its outputs).

    python -m stages.recognise VIDEO [VIDEO ...] [--set s2] [--out recognised.json] [--sheet DIR]

Each input is one person doing one activity: a video (any format OpenCV decodes), a silhouette file
(``.npz`` as ``data/silhouettes/`` holds them) or a folder of mask images (one per frame, in name
order, foreground non-zero). It goes the pipeline's way with the configuration of ``params.yaml``
(``FQHMA_PARAMS``; the same ``extract.*``, ``tracking.*``, ``circle.*`` and ``qnt.*`` that built the
templates): background subtraction, condensation tracking (``tracking.runs`` times, the runs in
parallel over ``tracking.n_jobs`` processes), quantisation, its QNT; then the nearest
of the templates in ``data/qnt.parquet`` (those of ``--set``'s activities and training environments,
else all). Before any work it asks DVC whether ``data/qnt.parquet`` is up to date with the
configuration and the code (``--allow-stale`` goes on regardless).

Prints one line per input and, with ``--out``, writes every answer as JSON: the class, the distance
to each class's nearest template, that template, the margin to the next class, whether the query is
unlike every template (``novel``) and warnings about the track. An input that fails is reported with
its reason; the others go on, and the exit status is 2.
"""
from __future__ import annotations

import argparse
import logging
import math
import re
import sys
from pathlib import Path

import numpy as np

from stages._common import ConfigError, load_params, require

log = logging.getLogger("fqhma.recognition.footage")

QNT = Path("data/qnt.parquet")
SILHOUETTES = Path("data/silhouettes")
IMAGE_SUFFIXES = (".png", ".bmp", ".jpg", ".jpeg", ".tif", ".tiff", ".pgm", ".ppm")


class InputError(ValueError):
    """One input cannot be recognised; the message names the file and the problem."""


# ----------------------------------------------------------------------------- inputs
def read_mask_folder(folder: Path) -> np.ndarray:
    """Mask images of a folder, one per frame in name order (numbers as numbers: frame_2 before frame_10)
    -> bool (T, H, W); foreground: grey level >= 128."""
    import cv2

    files = sorted((p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=_natural)
    if not files:
        raise InputError(f"{folder}: no mask images ({', '.join(IMAGE_SUFFIXES)}) in the folder")
    masks = []
    for f in files:
        m = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        if m is None:
            raise InputError(f"{f}: not a readable image")
        if masks and m.shape != masks[0].shape:
            raise InputError(f"{f}: {m.shape[1]}x{m.shape[0]} px, the folder's first mask is "
                             f"{masks[0].shape[1]}x{masks[0].shape[0]}")
        masks.append(m >= 128)  # (not > 0: JPEG noise around a black background)
    return np.stack(masks)


def _natural(path: Path):
    """Sort key that puts frame_2 before frame_10."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


def read_background(path: Path, shape, dec=None, max_frames: int = 300) -> np.ndarray:
    """The empty scene, BGR float32 (H, W, 3), scaled to the frames' ``shape`` (H, W): an image, or
    the median of a video of the same scene (``dec`` decodes it)."""
    import cv2

    from fqhma.data.silhouettes import median_background

    if not path.exists():
        raise InputError(f"{path}: no such background file")
    if path.suffix.lower() in IMAGE_SUFFIXES:
        bg = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bg is None:
            raise InputError(f"{path}: not a readable image")
    else:
        frames = dec.read(path)
        if frames.ndim != 4 or len(frames) == 0:
            raise InputError(f"{path}: no colour frames to take a background from")
        bg = np.clip(median_background(frames, max_frames), 0, 255).astype(np.uint8)
    H, W = shape
    if bg.shape[:2] != (H, W):
        if abs(bg.shape[1] / bg.shape[0] - W / H) > 0.02:
            raise InputError(f"{path}: {bg.shape[1]}x{bg.shape[0]} px does not have the video's aspect ({W}x{H})")
        bg = cv2.resize(bg, (W, H), interpolation=cv2.INTER_AREA)
    return bg.astype(np.float32)


def silhouettes(path: Path, args, extract, templates_fps: float, templates_height: int):
    """The input's silhouettes at the templates' frame rate and size: ``(masks, info)``."""
    from fqhma.recognition.footage import match_frame_rate, resize_frames, resize_masks
    from fqhma.data.silhouettes import extract_silhouettes, segment
    from fqhma.data.video import Decoder, probe

    params, isolate, timeout = extract
    info = {}
    if path.is_dir() or path.suffix.lower() == ".npz":
        if args.background:
            raise InputError(f"{path}: --background applies to videos, not to masks")
        if path.is_dir():
            masks = read_mask_folder(path)
        else:
            from fqhma.io import load_masks

            masks = load_masks(path)
        fps = args.fps or templates_fps
        info["silhouettes"] = "given"
    else:
        with Decoder(isolate=isolate, timeout=timeout) as dec:
            container_fps = dec.call(probe, path, what=str(path)).fps
            # (only as far as --frames needs: a long clip at full size need not fit in memory)
            frames = dec.read(path, max_frames=None if args.frames is None else args.frames[1])
            bg = None
            if args.background:  # read now, with the same decoder; scaled once the frames are
                bg = read_background(Path(args.background), frames.shape[1:3], dec, params.background_frames)
        fps = args.fps or container_fps
        if not (np.isfinite(fps) and fps > 0):
            log.warning("%s: the container gives no frame rate; taken as the templates' %.3g frames/s (--fps sets it)",
                        path, templates_fps)
            fps = templates_fps
        masks = None
    info["source_fps"] = float(fps)
    T = len(masks) if masks is not None else len(frames)
    if args.frames is not None:
        start, stop = args.frames
        if start >= T:
            raise InputError(f"{path}: --frames starts at {start}, the input has {T} frames")
        stop = T if stop is None else min(stop, T)
        if stop - start < 2:
            raise InputError(f"{path}: --frames {start}:{stop} leaves {stop - start} frame(s) of {T}: at least 2 needed")
        if masks is not None:
            masks = masks[start:stop]
        else:
            frames = frames[start:stop]
        T = stop - start
        info["frames_range"] = [int(start), int(stop)]
    keep = match_frame_rate(T, fps, templates_fps) if args.match_fps else np.arange(T)
    info["fps"] = float(templates_fps) if len(keep) != T or not np.array_equal(keep, np.arange(T)) else float(fps)
    H = (masks if masks is not None else frames).shape[1]
    height = H
    if args.height == "auto":
        height = min(H, templates_height)
    elif args.height != "none":
        height = int(args.height)
    info.update(source_height=int(H), height=int(height), source_frames=int(T), frames=int(len(keep)))
    if masks is not None:
        return resize_masks(masks[keep], height), info
    frames = resize_frames(frames[keep], height)
    if bg is not None:
        import cv2

        bg = cv2.resize(bg, (frames.shape[2], frames.shape[1]), interpolation=cv2.INTER_AREA)
        if Path(args.background).suffix.lower() in IMAGE_SUFFIXES:
            info["silhouettes"] = f"against {args.background}"
            return segment(frames, bg, params), info
        # a video of the scene: its median repairs this video's median where the person stood (the
        # extract stage's donors, registered to this view)
        if params.donors == 0:
            raise InputError(f"{args.background}: a background video is used as a donor, and extract.donors = 0 "
                             "turns donors off; give an image of the empty scene instead")
        masks, rinfo = extract_silhouettes(frames, params, donors=[bg.astype(np.uint8)])
        info["silhouettes"] = (f"against the video's median background repaired from {args.background}"
                               if rinfo["donors_used"] else
                               f"against the video's median background ({args.background} did not register)")
        return masks, info
    info["silhouettes"] = "against the video's median background"
    masks, _ = extract_silhouettes(frames, params)
    return masks, info


# ----------------------------------------------------------------------------- templates
def load_templates(cfg, set_name, exclude_subjects):
    """The templates to recognise with: ``(QNTClassifier, ids DataFrame, the qnt table's info, fps, frame
    height)``; fps and height are the medians over the chosen templates' sequences."""
    import pandas as pd

    from fqhma.recognition.qnt import QNTClassifier, read_qnt

    if not QNT.exists():
        raise FileNotFoundError(f"{QNT}: no templates; run `dvc repro` first")
    X, ids, info = read_qnt(QNT)
    keep = np.ones(len(ids), bool)
    if set_name is not None:
        sets = require(cfg, "dataset.sets", lambda v: len(v) >= 1, "a mapping of protocol sets")
        if set_name not in sets:
            raise ConfigError(f"--set {set_name!r} is not a key of dataset.sets: allowed {sorted(sets)}")
        acts = list(require(cfg, f"dataset.sets.{set_name}.activities", lambda a: len(a) >= 2, "a list of activities"))
        envs = [str(e) for e in require(cfg, f"dataset.sets.{set_name}.train_environments", lambda a: len(a) >= 1,
                                        "a non-empty list")]
        keep &= ids["activity"].isin(acts).to_numpy() & ids["environment"].astype(str).isin(envs).to_numpy()
    if exclude_subjects:
        unknown = sorted(set(exclude_subjects) - set(ids["subject"]))
        if unknown:
            raise ConfigError(f"--exclude-subject {unknown}: no template has that subject")
        keep &= ~ids["subject"].isin(exclude_subjects).to_numpy()
    ids = ids[keep].reset_index(drop=True)
    if len(ids) == 0:
        raise ConfigError(f"{QNT}: no templates left for --set {set_name!r} without subjects {exclude_subjects}")
    clf = QNTClassifier.from_info(info).fit(X[keep], ids["activity"].to_numpy())
    fps, height = 25.0, 144
    index = SILHOUETTES / "index.parquet"
    if index.exists():
        idx = pd.read_parquet(index, columns=["sequence_id", "fps", "height"])
        idx = idx[idx["sequence_id"].isin(ids["sequence_id"])]
        if len(idx):
            fps, height = float(idx["fps"].median()), int(idx["height"].median())
    else:
        log.warning("%s: missing; taking the templates as %g frames/s, %d px high", index, fps, height)
    return clf, ids, info, fps, height


def check_templates(info: dict, circle: dict, qnt: dict, skeleton: str) -> None:
    """The templates' own record of their circle, skeleton and QNT options (``data/qnt.parquet``'s
    metadata) against the configuration; a difference is a ConfigError naming the key."""
    record = {**info, **(info.get("velocity_features") or {})}
    for k, v in {**circle, "skeleton": skeleton, **qnt}.items():
        if k not in record or record[k] == "":
            continue
        have = record[k]
        same = (list(have) == list(v)) if isinstance(v, (list, tuple)) else \
            (have is None and v is None) or have == v or _same_number(have, v)
        if not same:
            raise ConfigError(f"{QNT} was built with {k} = {have!r}, params.yaml says {v!r}: "
                              "run `dvc repro` to rebuild the templates")


def _same_number(a, b) -> bool:
    try:
        return not isinstance(a, bool) and not isinstance(b, bool) and float(a) == float(b)
    except (TypeError, ValueError):
        return False


def stale_stages() -> list[str] | None:
    """Stages up to ``qnt`` whose outputs DVC finds out of date (None when this is no DVC project)."""
    try:
        from dvc.exceptions import NotDvcRepoError
        from dvc.repo import Repo
    except ImportError:  # pragma: no cover - dvc is a dependency
        return None
    from dvc.exceptions import DvcException

    try:
        with Repo(".") as repo:
            status = repo.status(targets=["qnt"], with_deps=True)
    except NotDvcRepoError:
        log.warning("not in a DVC project: cannot check that %s is up to date with params.yaml and the code", QNT)
        return None
    except DvcException as e:  # a running `dvc repro` holds the lock, a broken dvc.yaml, ...
        raise ConfigError(f"cannot ask DVC whether {QNT} is up to date ({type(e).__name__}: {e}); "
                          "wait for the other DVC command, or pass --allow-stale") from None
    return sorted(status)


# ----------------------------------------------------------------------------- the command
def _frame_range(text: str):
    try:
        a, b = text.split(":")
        start, stop = int(a) if a else 0, int(b) if b else None
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: START:STOP with integers (0-based, STOP excluded)") from None
    if start < 0 or (stop is not None and stop <= start + 1):
        raise argparse.ArgumentTypeError(f"{text!r}: needs 0 <= START and at least two frames")
    return start, stop


def parse_args(argv):
    p = argparse.ArgumentParser(prog="python -m stages.recognise", description=__doc__.split("\n\n")[0])
    p.add_argument("inputs", nargs="+", type=Path, help="videos, .npz silhouette files or folders of mask images")
    p.add_argument("--set", dest="set_name", help="protocol set of dataset.sets: its activities and training "
                   "environments give the templates (default: every template)")
    p.add_argument("--exclude-subject", action="append", default=[], metavar="SUBJECT",
                   help="leave this subject's templates out (to recognise one of the dataset's own videos fairly)")
    p.add_argument("--background", help="an image of the empty scene, or a video of the same scene in which "
                   "people move (default: the video's own median, which holds a person who stays in place)")
    p.add_argument("--frames", type=_frame_range, metavar="START:STOP",
                   help="only these frames of each input (0-based, STOP excluded; either may be left out)")
    p.add_argument("--fps", type=float, help="the input's frame rate (default: the container's; masks: the templates')")
    p.add_argument("--no-match-fps", dest="match_fps", action="store_false",
                   help="keep every frame (default: resample in time to the templates' frame rate)")
    p.add_argument("--height", default="auto", help="auto (shrink to the templates' frame height) | none | rows")
    p.add_argument("--id", dest="sequence_id", help="the sequence id (seeds the tracker; default: the file's stem)")
    p.add_argument("--out", type=Path, help="write the answers as JSON here")
    p.add_argument("--sheet", type=Path, help="write a contact sheet of each track here (<id>.png)")
    p.add_argument("--allow-stale", action="store_true", help="recognise even if data/qnt.parquet is out of date")
    a = p.parse_args(argv)
    if a.sequence_id and len(a.inputs) > 1:
        p.error("--id needs a single input")
    if a.fps is not None and not (np.isfinite(a.fps) and a.fps > 0):
        p.error(f"--fps {a.fps}: must be > 0")
    if a.height not in ("auto", "none") and not (a.height.isdigit() and int(a.height) >= 16):
        p.error(f"--height {a.height!r}: auto, none or an integer >= 16")
    return a


def _track_run(job):
    """Worker: one tracker run of a query (masks, tracker params dict, seed) -> column dict."""
    from fqhma.tracking.filter import TrackerParams, track_sequence

    masks, params, seed = job
    return track_sequence(masks, TrackerParams.from_dict(params), seed)


def track_runs(masks: np.ndarray, tp: dict, sequence_id: str, pool=None) -> list[dict]:
    """The ``tracking.runs`` tracks of one query, seeded as the track stage seeds its runs
    (``tp``: :func:`fqhma.tracking.filter.tracking_params`); in ``pool``'s processes when one is given (the same
    tracks: each run is a function of its seed only)."""
    from fqhma.tracking.seeds import run_seed

    jobs = [(masks, tp["params"], run_seed(tp["seed"], sequence_id, r)) for r in range(tp["runs"])]
    return list(pool.map(_track_run, jobs) if pool is not None and len(jobs) > 1 else map(_track_run, jobs))


def run(cfg, args) -> int:
    from concurrent.futures.process import BrokenProcessPool

    from fqhma.io import write_json
    from fqhma.fuzzy.circle import ID_COLUMNS
    from fqhma.recognition.footage import novelty_threshold, recognise, sequence_qnt, track_quality, track_table
    from fqhma.tracking.filter import TrackerParams
    from fqhma.data.silhouettes import subtraction_params
    from fqhma.fuzzy.circle import circle_params
    from fqhma.recognition.qnt import qnt_params
    from fqhma.tracking.filter import tracking_params

    extract = subtraction_params(cfg)
    tp = tracking_params(cfg)
    circle = circle_params(cfg)
    qnt = qnt_params(cfg)
    skeleton = tp["params"]["skeleton"]
    if not args.allow_stale:
        stale = stale_stages()
        if stale:
            raise ConfigError(f"{QNT} is out of date with params.yaml or the code (dvc status: {', '.join(stale)}): "
                              "run `dvc repro`, or pass --allow-stale")
    clf, ids, info, fps, height = load_templates(cfg, args.set_name, args.exclude_subject)
    check_templates(info, circle, qnt, skeleton)
    have = sorted(set(ids.groupby("sequence_id")["run"].nunique()))
    if have != [tp["runs"]]:
        raise ConfigError(f"{QNT} holds {have} tracker run(s) per sequence, tracking.runs = {tp['runs']}: "
                          "run `dvc repro` to rebuild the templates")
    log.info("templates' frame rate %.3g frames/s, frame height %d px (queries are brought to these)", fps, height)
    threshold = novelty_threshold(clf, ids["subject"].to_numpy())
    tracker = TrackerParams.from_dict(tp["params"])
    log.info("templates: %d of %d classes (%s) from %s", len(ids), len(clf.classes_), ", ".join(clf.classes_), QNT)
    pool = None
    if tp["n_jobs"] > 1 and tp["runs"] > 1:  # a query's runs in parallel (tracking.n_jobs); the same tracks
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(max_workers=min(tp["n_jobs"], tp["runs"]), mp_context=mp.get_context("spawn"))
    answers, failed = [], 0
    try:
        for path in args.inputs:
            sid = args.sequence_id or path.stem
            try:
                if not path.exists():
                    raise InputError(f"{path}: no such file or folder")
                masks, sinfo = silhouettes(path, args, extract, fps, height)
                seen = int((masks.reshape(len(masks), -1).sum(1) >= tracker.min_area).sum())
                if seen == 0:
                    raise InputError(f"{path}: no silhouette in any frame ({sinfo['silhouettes']}): a person who stays "
                                     "in place is part of the median background; give --background")
                tracks, qs = [], []
                try:
                    outs = track_runs(masks, tp, sid, pool)
                except BrokenProcessPool:  # a worker died (out of memory?): serially from here on
                    log.warning("%s: a tracker process died; the runs are tracked one after another from here on",
                                path)
                    pool.shutdown(cancel_futures=True)
                    pool = None
                    outs = track_runs(masks, tp, sid)
                for out in outs:
                    track = track_table(out, sid, skeleton)
                    if not np.isfinite(track.drop(columns=list(ID_COLUMNS))
                                       .to_numpy(float)).all():
                        raise InputError(f"{path}: the track has non-finite values")
                    tracks.append((out, track))
                    qs.append(sequence_qnt(track, skeleton, circle, qnt)[0])
                res = recognise(clf, ids, np.stack(qs), threshold)
                out, track = tracks[0]
                quality, warn = track_quality(out)  # of the first run
                quality["runs"] = len(qs)
                if res.novel:
                    warn.append(f"unlike every template: nearest at {res.distances[res.activity]:.3g}, beyond the "
                                f"templates' own {threshold:.3g} (the activity may be none of "
                                f"{', '.join(clf.classes_)})")
                res.warnings = warn
                if args.sheet is not None:
                    from fqhma.tracking.drawing import track_contact_sheet, write_png

                    args.sheet.mkdir(parents=True, exist_ok=True)
                    write_png(args.sheet / f"{sid}.png", track_contact_sheet(
                        masks, track, skeleton, width_scale=tracker.likelihood.width_scale, title=sid))
                ans = {"input": str(path), "sequence_id": sid, **res.as_dict(), **quality, **sinfo}
                nxt = sorted(res.distances.items(), key=lambda kv: kv[1])[1:2]
                print(f"{path}: {res.activity} (nearest {res.nearest['sequence_id']} at {res.nearest['distance']:.3g}"
                      + (f"; next {nxt[0][0]} at {nxt[0][1]:.3g}" if nxt else "") + ")"
                      + "".join(f"\n  warning: {w}" for w in warn), flush=True)
            except (InputError, ValueError, FileNotFoundError) as e:
                failed += 1
                log.error("%s", e)
                ans = {"input": str(path), "sequence_id": sid, "error": str(e)}
            except Exception as e:  # anything else about this input (unreadable folder, decoder, memory): go on
                failed += 1
                log.debug("%s", path, exc_info=True)
                msg = f"{path}: {type(e).__name__}: {e}"
                log.error("%s", msg)
                ans = {"input": str(path), "sequence_id": sid, "error": msg}
            answers.append(ans)
            if args.out is not None:  # after every input: what is done is not lost
                write_json(args.out, _finite({"templates": {
                    "file": str(QNT), "set": args.set_name, "n": int(len(ids)),
                    "classes": [str(c) for c in clf.classes_],
                    "excluded_subjects": list(args.exclude_subject), "fps": fps, "height": height,
                    "runs": int(tp["runs"])}, "answers": answers}))
    finally:  # (also when an error escapes the loop)
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    return 2 if failed else 0


def _finite(obj):
    """JSON without NaN or infinities (null instead): a margin with one class, a threshold with one subject."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def main(argv=None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
                        stream=sys.stderr)
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return run(load_params(), args)
    except (ConfigError, FileNotFoundError, ValueError) as e:
        log.error("%s", e)
        return 2


if __name__ == "__main__":
    sys.exit(main())
