"""The ``fqhma`` command: recognise, describe and segment your own footage with the pipeline's templates.

    fqhma recognise VIDEO [VIDEO ...] [--out answers.json] [--overlay out.mp4] [--gif out.gif]
    fqhma describe VIDEO [--out description.json]
    fqhma segment LONG_VIDEO [--window 0.8] [--step 0.2] [--out segments.json] [--csv segments.csv] [--follow]

Run in the project (the folder of ``dvc.yaml``): the configuration is ``params.yaml`` (or
``FQHMA_PARAMS``, ``--params``) and the templates ``data/qnt.parquet`` (or ``--templates DIR``), the
pipeline's outputs. Every argument and input is checked before any work; a bad one gets one line
naming it and exit status 2. This module is the command only: reading the footage, tracking,
recognising, describing, segmenting and drawing are :mod:`fqhma.recognition`'s. It is also where the
project's layout is known (``params.yaml``, ``data/``, and DVC, asked whether the templates are up
to date with the configuration and the code).
"""
from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import sys
from pathlib import Path

import numpy as np

from fqhma.config import ConfigError
from fqhma.recognition.inputs import FootageOptions, InputError

log = logging.getLogger("fqhma.cli")

PARAMS = "params.yaml"
OVERLAY_SUFFIXES = (".mp4", ".avi")


# ----------------------------------------------------------------------------- argument checks
def _frame_range(text: str):
    try:
        a, b = text.split(":")
        start, stop = int(a) if a else 0, int(b) if b else None
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: START:STOP with integers (0-based, STOP excluded)") from None
    if start < 0 or (stop is not None and stop <= start + 1):
        raise argparse.ArgumentTypeError(f"{text!r}: needs 0 <= START and at least two frames (STOP >= START + 2)")
    return start, stop


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a number > 0") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be > 0")
    return v


def _non_negative(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a number >= 0") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be >= 0")
    return v


def _height(text: str):
    if text in ("auto", "none"):
        return text
    if text.isdigit() and int(text) >= 16:
        return int(text)
    raise argparse.ArgumentTypeError(f"{text!r}: auto, none or an integer >= 16 (rows)")


def _spec_type(spec, kind):
    """An argparse type: ``kind`` (int or float) of the text, then the :class:`fqhma.config.Spec`'s check."""
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: allowed {spec.allowed}") from None
        if not spec(v):
            raise argparse.ArgumentTypeError(f"{text!r}: allowed {spec.allowed}")
        return v
    return parse


def add_shot_options(p: argparse.ArgumentParser) -> None:
    """``--no-shots`` and one ``--shot-NAME`` per field of :class:`fqhma.data.shots.ShotParams` (its
    default and check are the field's)."""
    from dataclasses import fields

    from fqhma.data.shots import HELP, ShotParams

    p.add_argument("--no-shots", dest="shots", action="store_false",
                   help="do not cut the input at its scene cuts (default: each shot its own background, track and windows)")
    for f in fields(ShotParams):
        p.add_argument(f"--shot-{f.name.replace('_', '-')}", dest=f"shot_{f.name}", default=f.default,
                       type=_spec_type(f.metadata["spec"], type(f.default)), metavar=f.name.upper(),
                       help=f"{HELP[f.name]} (default %(default)s)")


def shot_params(args):
    """The :class:`fqhma.data.shots.ShotParams` of the ``--shot-*`` options (None with ``--no-shots``)."""
    from dataclasses import fields

    from fqhma.data.shots import ShotParams

    if not args.shots:
        return None
    return ShotParams(**{f.name: getattr(args, f"shot_{f.name}") for f in fields(ShotParams)})


def join_option_values(argv: list[str], options=("--frames",)) -> list[str]:
    """``--frames -5:10`` as ``--frames=-5:10``: argparse takes a value that starts with ``-`` for an
    option and says only "expected one argument"; joined, the value's own check names the problem."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in options and i + 1 < len(argv) and argv[i + 1].startswith("-") and argv[i + 1][1:2].isdigit():
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def check_output(path: Path, flag: str, directory: bool = False, suffixes=None) -> None:
    """An output path can be written: no part of its folder is a file, the folder (or the nearest
    existing one) is writable, the path is not a folder (``directory``: is not a file), and its
    suffix is one of ``suffixes``. InputError naming the option otherwise."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(f"{flag} {path}: the file name must end in {' or '.join(suffixes)}")
    if directory:
        if path.exists() and not path.is_dir():
            raise InputError(f"{flag} {path}: is a file, a folder is needed")
    elif path.is_dir():
        raise InputError(f"{flag} {path}: is a folder, a file name is needed")
    parent = path if directory else path.parent
    p = parent
    while not p.exists():
        p = p.parent
    if not p.is_dir():
        raise InputError(f"{flag} {path}: {p} is a file, not a folder")
    if not os.access(p, os.W_OK):
        raise InputError(f"{flag} {path}: {p} is not writable")


def add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", dest="set_name", help="protocol set of dataset.sets: its activities and training "
                   "environments give the templates (default: every template)")
    p.add_argument("--exclude-subject", action="append", default=[], metavar="SUBJECT",
                   help="leave this subject's templates out (to recognise one of the dataset's own videos fairly)")
    p.add_argument("--background", type=Path, help="an image of the empty scene, or a video of the same scene in "
                   "which people move (default: the video's own median, which holds a person who stays in place)")
    p.add_argument("--frames", type=_frame_range, metavar="START:STOP",
                   help="only these frames of each input (0-based, STOP excluded; either may be left out)")
    p.add_argument("--fps", type=_positive, help="the input's frame rate (default: the container's; masks: the templates')")
    p.add_argument("--no-match-fps", dest="match_fps", action="store_false",
                   help="keep every frame (default: resample in time to the templates' frame rate)")
    p.add_argument("--height", type=_height, default="auto",
                   help="auto (shrink to the templates' frame height) | none | rows (>= 16)")
    p.add_argument("--id", dest="sequence_id", help="the sequence id (seeds the tracker; default: the file's stem)")
    p.add_argument("--templates", type=Path, help="folder holding the templates' qnt.parquet (and silhouettes/"
                   "index.parquet for their frame rate and height); default: the project's data/")
    p.add_argument("--params", type=Path, help="the configuration (default: FQHMA_PARAMS or params.yaml)")
    p.add_argument("--allow-stale", action="store_true", help="go on even if DVC finds the templates out of date")
    p.add_argument("--overlay", type=Path, help="write an annotated video here (.mp4 or .avi); one input only")
    p.add_argument("--gif", type=Path, help="write a small animated preview here (.gif); one input only")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fqhma", description="Recognise, describe and segment human motion in your "
                                "own footage with the pipeline's fuzzy qualitative templates.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    r = sub.add_parser("recognise", help="name the activity of each video (nearest template, with its margin)",
                       description="Name the activity of each input: one person doing one activity.")
    r.add_argument("inputs", nargs="+", type=Path, help="videos, .npz silhouette files or folders of mask images")
    add_common(r)
    r.add_argument("--out", type=Path, help="write the answers as JSON here")
    r.add_argument("--sheet", type=Path, help="write a contact sheet of each track into this folder (<id>.png)")
    r.set_defaults(func=cmd_recognise)
    d = sub.add_parser("describe", help="describe the motion in words: limbs' ranges, cycle, coordination, lean, travel",
                       description="Describe each input's motion from its fuzzy qualitative states.")
    d.add_argument("inputs", nargs="+", type=Path, help="videos, .npz silhouette files or folders of mask images")
    add_common(d)
    d.add_argument("--out", type=Path, help="write the descriptions as JSON here")
    d.set_defaults(func=cmd_describe)
    s = sub.add_parser("segment", help="cut a long video into actions (sliding windows, smoothed over time)",
                       description="Cut one long input into segments of one activity each.")
    s.add_argument("inputs", nargs=1, type=Path, metavar="INPUT",
                   help="a video, .npz silhouette file or folder of mask images; with --follow also a camera index")
    add_common(s)
    from fqhma.recognition.segment import DEFAULT_STEP_S, DEFAULT_SWITCH_COST, DEFAULT_WINDOW_S

    s.add_argument("--window", type=_positive, default=DEFAULT_WINDOW_S, help="seconds per window (default %(default)s)")
    s.add_argument("--step", type=_positive, default=DEFAULT_STEP_S, help="seconds between windows (default %(default)s)")
    s.add_argument("--switch-cost", type=_non_negative, default=DEFAULT_SWITCH_COST,
                   help="cost of a change of activity in the smoothing, QNT distance units (default %(default)s)")
    add_shot_options(s)
    s.add_argument("--out", type=Path, help="write the segments as JSON here")
    s.add_argument("--csv", type=Path, help="write the segments as CSV here (for dvc plots)")
    s.add_argument("--follow", action="store_true", help="read the input as it grows (a video or folder being "
                   "written, or a camera index) and print each segment as soon as it is decided")
    s.add_argument("--idle", type=_positive, default=5.0, help="--follow: stop after this many seconds without a new frame")
    s.set_defaults(func=cmd_segment)
    return p


def parse_args(argv):
    p = build_parser()
    a = p.parse_args(join_option_values(list(argv)))
    if a.sequence_id and len(a.inputs) > 1:
        p.error("--id needs a single input")
    for flag in ("overlay", "gif"):
        if getattr(a, flag) is not None and len(a.inputs) > 1:
            p.error(f"--{flag} needs a single input")
    if a.command == "segment" and a.step > a.window:
        p.error(f"--step {a.step} is longer than --window {a.window}")
    return a


# ----------------------------------------------------------------------------- the project
def load_config(args):
    from omegaconf import OmegaConf

    p = Path(args.params or os.environ.get("FQHMA_PARAMS", PARAMS))
    if not p.exists():
        raise FileNotFoundError(f"{p}: no params file; run in the project (compose it with `python -m stages.compose`) "
                                "or pass --params FILE")
    return OmegaConf.load(p)


def stale_stages() -> list[str] | None:
    """Stages up to ``qnt`` whose outputs DVC finds out of date (None when this is no DVC project)."""
    from dvc.exceptions import DvcException, NotDvcRepoError
    from dvc.repo import Repo

    try:
        with Repo(".") as repo:
            status = repo.status(targets=["qnt"], with_deps=True)
    except NotDvcRepoError:
        log.warning("not in a DVC project: cannot check that the templates are up to date with params.yaml and the code")
        return None
    except DvcException as e:  # a running `dvc repro` holds the lock, a broken dvc.yaml, ...
        raise ConfigError(f"cannot ask DVC whether the templates are up to date ({type(e).__name__}: {e}); "
                          "wait for the other DVC command, or pass --allow-stale") from None
    return sorted(status)


class WorkerDied(RuntimeError):
    """A worker process of the tracker runs' pool died (out of memory, killed): the input's runs are lost
    and the pool is broken."""


class Job:
    """Everything checked before any work: the options, the settings, the templates, the inputs."""

    def __init__(self, args):
        from fqhma.compute import compute_params
        from fqhma.data.video import Decoder
        from fqhma.recognition.footage import Settings
        from fqhma.recognition.inputs import check_background, inspect_input
        from fqhma.recognition.templates import DEFAULT_FOLDER, check_templates, load_templates, templates_file

        self.args = args
        for flag, directory, suffixes in (("out", False, None), ("sheet", True, None), ("csv", False, None),
                                          ("overlay", False, OVERLAY_SUFFIXES), ("gif", False, (".gif",))):
            if getattr(args, flag, None) is not None:
                check_output(getattr(args, flag), f"--{flag}", directory, suffixes)
        self.options = FootageOptions(args.background, args.frames, args.fps, args.match_fps, args.height)
        cfg = load_config(args)
        self.settings = Settings.from_config(cfg)
        self.compute = compute_params(cfg)  # where the tracker runs go (compute.*; never changes an answer)
        folder = args.templates or DEFAULT_FOLDER
        templates_file(folder)  # (before asking DVC: "no templates" says more than "out of date")
        if args.templates is None and not args.allow_stale:
            stale = stale_stages()
            if stale:
                raise ConfigError(f"the templates are out of date with params.yaml or the code (dvc status: "
                                  f"{', '.join(stale)}): run `dvc repro`, or pass --allow-stale")
        from omegaconf import OmegaConf

        sets = OmegaConf.select(cfg, "dataset.sets", default=None)
        self.templates = load_templates(folder, None if sets is None else OmegaConf.to_container(sets),
                                        args.set_name, args.exclude_subject)
        check_templates(self.templates.info, self.settings.circle, self.settings.qnt, self.settings.skeleton,
                        self.templates.file)
        tp = self.settings.tracking
        if self.templates.runs != tp["runs"]:
            raise ConfigError(f"{self.templates.file} holds {self.templates.runs} tracker run(s) per sequence, "
                              f"tracking.runs = {tp['runs']}: run `dvc repro` to rebuild the templates")
        extract = self.settings.extract
        self.decoder = Decoder(isolate=extract[1], timeout=extract[2])
        self.infos = []
        if args.background is not None:
            check_background(args.background, self.decoder)
        bad = []
        follow = getattr(args, "follow", False)
        for path in args.inputs:
            if follow:
                continue  # (a growing input or a camera: checked as it is opened)
            try:
                self.infos.append(inspect_input(path, self.options, self.decoder))
            except InputError as e:
                bad.append(str(e))
        if bad:
            raise InputError("\n".join(bad))
        log.info("templates: %d of %d classes (%s) from %s; their frame rate %.3g frames/s, frame height %d px",
                 len(self.templates.ids), len(self.templates.classes), ", ".join(self.templates.classes),
                 self.templates.file, self.templates.fps, self.templates.height)

    def executor(self):
        """The executor of the tracker runs (:func:`fqhma.compute.executor` of ``compute.*``; a local pool or
        cluster of at most ``tracking.runs`` workers), a context manager: its workers stop on leaving."""
        from fqhma.compute import executor

        return executor(self.compute, n_tasks=self.settings.tracking["runs"])

    def read(self, path, shots=None):
        """The input at the templates' rate and size (:func:`fqhma.recognition.inputs.read_footage`)."""
        from fqhma.recognition.inputs import read_footage

        t = self.templates
        return read_footage(path, self.options, self.settings.extract, t.fps, t.height, self.decoder, shots)

    @contextlib.contextmanager
    def _workers(self, path):
        """:class:`WorkerDied` for a process of the executor's pool that died while tracking ``path``."""
        from concurrent.futures.process import BrokenProcessPool

        try:
            yield
        except BrokenProcessPool:
            raise WorkerDied(f"{path}: a tracker worker process died (out of memory, or killed) before its "
                             f"{self.settings.tracking['runs']} runs were tracked; compute.n_jobs = 1 tracks "
                             "them in this process") from None

    def analyse(self, path, ex):
        """Read, track on ``ex`` (:meth:`executor`): ``(Footage, Analysis)``."""
        from fqhma.recognition.footage import analyse

        foot = self.read(path)
        with _silhouette_hint(path, foot), self._workers(path):
            return foot, analyse(foot.masks, foot.fps, self.settings, self.args.sequence_id or Path(path).stem,
                                 ex, str(path))

    def analyse_shots(self, path, ex, shots=None):
        """Read, cut the input into shots (``shots``: :class:`fqhma.data.shots.ShotParams`; None: one
        shot), a video's each with its own background, each with its own track: ``(Footage, Analysis, the
        shots (n, 2) frame bounds, the shots with no silhouette)``."""
        from fqhma.data.shots import shot_bounds
        from fqhma.recognition.segment import analyse_shots

        foot = self.read(path, shots)
        bounds = shot_bounds(foot.cuts, len(foot.masks))
        with _silhouette_hint(path, foot), self._workers(path):
            an, empty = analyse_shots(foot.masks, foot.fps, self.settings, self.args.sequence_id or Path(path).stem,
                                      bounds, ex, str(path))
        return foot, an, bounds, empty

    def draw(self, foot, an, rec=None, labels=None):
        """The overlay and the GIF preview, when asked for."""
        from fqhma.recognition.overlay import write_gif, write_overlay

        args = self.args
        if args.overlay is None and args.gif is None:
            return
        kw = dict(recognition=rec, labels=labels, circle=self.settings.circle,
                  width_scale=self.settings.tracker.likelihood.width_scale)
        if args.overlay is not None:
            write_overlay(args.overlay, foot, an, **kw)
        if args.gif is not None:
            write_gif(args.gif, foot, an, **kw)

    def close(self):
        self.decoder.close()


@contextlib.contextmanager
def _silhouette_hint(path, foot):
    """"No silhouette in any frame" from the tracking becomes an InputError saying why and what to do."""
    try:
        yield
    except ValueError as e:
        if "no silhouette" in str(e):
            raise InputError(f"{path}: no silhouette in any frame ({foot.info['silhouettes']}): a person who "
                             "stays in place is part of the median background; give --background") from None
        raise


def _finite(obj):
    """JSON without NaN or infinities (null instead): a margin with one class, a threshold with one subject."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def answer_line(path, res) -> str:
    """One line per answer: the class and its distance, the next class and its (the same kind of
    distance: class distances, averaged over the tracker runs), the nearest template."""
    order = sorted(res.distances.items(), key=lambda kv: kv[1])
    nxt = f"; next {order[1][0]} at {order[1][1]:.3g}" if len(order) > 1 else ""
    return (f"{path}: {res.activity} at {res.distances[res.activity]:.3g}{nxt}; margin {res.margin:.3g} "
            f"(nearest template {res.nearest['sequence_id']})") + "".join(f"\n  warning: {w}" for w in res.warnings)


def templates_record(job) -> dict:
    t = job.templates
    return {"file": str(t.file), "set": job.args.set_name, "n": int(len(t.ids)), "classes": t.classes,
            "excluded_subjects": list(job.args.exclude_subject), "fps": t.fps, "height": t.height,
            "runs": int(job.settings.tracking["runs"])}


def _attempt(job, work, path, ex):
    """``work(path, ex)``'s record, or the input's error record: ``(record, the error or None)``."""
    sid = job.args.sequence_id or Path(path).stem
    try:
        return work(path, ex), None
    except (InputError, ValueError, FileNotFoundError, WorkerDied) as e:
        log.error("%s", e)
        return {"input": str(path), "sequence_id": sid, "error": str(e)}, e
    except Exception as e:  # noqa: BLE001 - anything else about this input (decoder, memory): go on
        log.debug("%s", path, exc_info=True)
        msg = f"{path}: {type(e).__name__}: {e}"
        log.error("%s", msg)
        return {"input": str(path), "sequence_id": sid, "error": msg}, e


def _each_input(job, work):
    """Run ``work(path, ex) -> record`` on each input, ``ex`` the tracker runs' executor (one for all the
    inputs); an input that fails at work is reported and the others go on (on a fresh executor after a
    worker died). Yields ``(records, failed)`` after each input."""
    records, failed = [], 0
    todo = list(job.args.inputs)
    while todo:
        with job.executor() as ex:
            while todo:
                rec, error = _attempt(job, work, todo.pop(0), ex)
                records.append(rec)
                failed += error is not None
                yield records, failed
                if isinstance(error, WorkerDied):
                    break  # (leaving the block stops the broken pool's processes)


def cmd_recognise(job) -> int:
    from fqhma.io import write_json
    from fqhma.recognition.inputs import IN_PLACE
    from fqhma.recognition.footage import recognise_analysis

    args = job.args

    def work(path, ex):
        foot, an = job.analyse(path, ex)
        res, quality = recognise_analysis(an, job.templates, job.settings)
        if foot.info.get("silhouettes") == IN_PLACE:
            res.warnings.append("the person stays in place and no --background was given: the background "
                                "comes from the video alone; give --background (an image or a video of the "
                                "empty scene) if the answer looks wrong")
        if args.sheet is not None:
            from fqhma.tracking.drawing import track_contact_sheet, write_png

            args.sheet.mkdir(parents=True, exist_ok=True)
            write_png(args.sheet / f"{an.sequence_id}.png", track_contact_sheet(
                an.masks, an.track, job.settings.skeleton, width_scale=job.settings.tracker.likelihood.width_scale,
                title=an.sequence_id))
        job.draw(foot, an, res)
        print(answer_line(path, res), flush=True)
        return {"input": str(path), "sequence_id": an.sequence_id, **res.as_dict(), **quality, **foot.info}

    failed = 0
    for answers, failed in _each_input(job, work):
        if args.out is not None:  # after every input: what is done is not lost
            write_json(args.out, _finite({"templates": templates_record(job), "answers": answers}))
    return 2 if failed else 0


def cmd_describe(job) -> int:
    from fqhma.io import write_json
    from fqhma.recognition.describe import describe
    from fqhma.recognition.footage import recognise_analysis

    args = job.args

    def work(path, ex):
        foot, an = job.analyse(path, ex)
        res, _ = recognise_analysis(an, job.templates, job.settings)
        d = describe(an, job.settings, res)
        job.draw(foot, an, res)
        print(f"{path}:\n" + "\n".join("  " + line for line in d["text"].splitlines()), flush=True)
        return {"input": str(path), "sequence_id": an.sequence_id, **d, "source": foot.info}

    failed = 0
    for records, failed in _each_input(job, work):
        if args.out is not None:
            write_json(args.out, _finite({"templates": templates_record(job), "descriptions": records}))
    return 2 if failed else 0


def segment_line(seg: dict) -> str:
    what = (f"{seg['activity']} margin {seg['margin']:.3g}" if seg["activity"] is not None
            else f"not recognised: {seg.get('note', '')}")
    return f"{seg['start']}–{seg['end']} ({seg['start_s']:.2f}–{seg['end_s']:.2f} s) {what}"


def write_segments(job, segments: list[dict], fps: float, extra: dict | None = None) -> None:
    from fqhma.io import write_json, write_text

    args = job.args
    if args.out is not None:
        write_json(args.out, _finite({"input": str(args.inputs[0]), "fps": fps, "window_s": args.window,
                                      "step_s": args.step, "switch_cost": args.switch_cost,
                                      "templates": templates_record(job), **(extra or {}), "segments": segments}))
    if args.csv is not None:
        rows = ["start,end,start_s,end_s,activity,margin"] + [
            f"{s['start']},{s['end']},{s['start_s']},{s['end_s']},{s['activity'] or ''},{s['margin']:.6g}" for s in segments]
        write_text(args.csv, "\n".join(rows) + "\n")


def cmd_segment(job) -> int:
    if job.args.follow:
        return follow(job)
    from fqhma.config import as_mapping
    from fqhma.recognition import segment as sg

    args = job.args
    path = args.inputs[0]
    with job.executor() as ex:
        foot, an, shots, empty = job.analyse_shots(path, ex, shot_params(args))
    bounds, window_shot = sg.shot_windows(shots, an.fps, args.window, args.step, empty)
    costs = sg.window_costs(an, bounds, job.templates, job.settings) if len(bounds) else np.zeros((0, 0))
    segs = sg.segment_shots(costs, bounds, window_shot, shots, job.templates.classes, args.switch_cost, empty)
    out = [s.as_dict(an.fps) for s in segs]
    for s in out:
        print(segment_line(s), flush=True)
    labels = np.empty(len(an.masks), object)
    for s in segs:
        labels[s.start:s.end] = f"{s.activity} (margin {s.margin:.2f})" if s.activity else f"({s.note})"
    job.draw(foot, an, labels=labels)
    write_segments(job, out, an.fps, {"frames": int(len(an.masks)), "source": foot.info,
                                      "windows": int(len(bounds)), "cuts": [int(c) for c in foot.cuts],
                                      "shot_detection": None if shot_params(args) is None else as_mapping(shot_params(args))})
    return 0


def follow(job) -> int:
    """``segment --follow``: frames as they arrive, segments as soon as decided, with their latency."""
    from fqhma.recognition.stream import StreamSegmenter, open_source

    args = job.args
    t = job.templates
    source = open_source(str(args.inputs[0]), job.options, t.fps, t.height, idle=args.idle)
    seg = StreamSegmenter(source, job.templates, job.settings, args.window, args.step, args.switch_cost,
                          job.options.background, sequence_id=args.sequence_id or "stream",
                          fps=job.options.fps, height=job.options.height, shots=shot_params(args))
    printed = []
    for s in seg.run():
        d = s.as_dict(seg.fps)
        d["latency_s"], d["lag_frames"] = round(s.latency_s, 3), int(s.lag_frames)
        printed.append(d)
        print(segment_line(d) + f" (decided {d['latency_s']:.2f} s after its last frame arrived, "
              f"{d['lag_frames']} frames later)", flush=True)
        write_segments(job, printed, seg.fps, {"frames": seg.n_frames, "lag_windows": seg.lag,
                                               "cuts": list(seg.cut_frames)})
    return 0


def main(argv=None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
                        stream=sys.stderr)
    args = parse_args(sys.argv[1:] if argv is None else argv)
    job = None
    try:
        job = Job(args)
        return args.func(job)
    except (ConfigError, FileNotFoundError, InputError, ValueError, WorkerDied) as e:
        for line in str(e).splitlines():
            log.error("%s", line)
        return 2
    finally:
        if job is not None:
            job.close()


if __name__ == "__main__":
    sys.exit(main())
