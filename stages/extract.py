"""Stage extract: the dataset at ``dataset.root`` -> foreground silhouettes (Sec. III-A).

Writes ``data/silhouettes/`` as a whole (``index.parquet`` + ``<sequence_id>.npz``, see
docs/architecture.md) and ``reports/skipped.json`` (sequences left out with ``dataset.on_error: skip``
and why; an empty list when none). ``extract.source``: ``video`` (background subtraction,
:mod:`fqhma.data.silhouettes`) or ``masks`` (Weizmann's official ``original_masks``; the synthetic
set's true silhouettes, the rendered body without its shadow: tracking on them measures the tracker
alone). A combined dataset
(``dataset.parts``, e.g. KTH + Weizmann for S3) takes ``masks`` per part: the official masks where the
part has them, video for the others (:func:`fqhma.data.datasets.part_sources`); the index's metadata
``sources`` records each part's.
"""
from __future__ import annotations

import json
import logging
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pyarrow as pa
from omegaconf import OmegaConf

from fqhma.config import from_config
from fqhma.data.datasets import (DatasetError, DatasetParams, Sequence, check_source, list_sequences,
                                 load_weizmann_masks, part_sources)
from fqhma.data.silhouettes import ExtractParams, extract_silhouettes, motion_span
from fqhma.io import atomic_dir, load_masks, pack_masks, save_masks, write_json, write_npz, write_parquet
from fqhma.data.video import Decoder, VideoError, avi_header
from stages._common import main, progress

log = logging.getLogger("fqhma.extract")

OUT_DIR = Path("data/silhouettes")
SKIPPED = Path("reports/skipped.json")

INDEX_SCHEMA = pa.schema(
    [("sequence_id", pa.string()), ("subject", pa.string()), ("activity", pa.string()),
     ("environment", pa.string()), ("repetition", pa.int32()), ("n_frames", pa.int32()),
     ("height", pa.int32()), ("width", pa.int32()), ("fps", pa.float64()),
     ("video", pa.string()), ("start_frame", pa.int32()), ("empty_frames", pa.int32())],
    metadata={
        "units": json.dumps({"n_frames": "frames", "height": "px", "width": "px", "fps": "frames/s",
                             "start_frame": "0-based frame of the video where the sequence starts",
                             "empty_frames": "frames without a silhouette"}),
        "meaning": json.dumps("one row per sequence; silhouettes in <sequence_id>.npz (np.packbits of bool "
                              "(T, H, W) along W, plus shape); video is relative to dataset.root ('' if none)"),
    })

# Stage errors that concern one sequence (the rest of the dataset can go on with on_error=skip).
SEQUENCE_ERRORS = (VideoError, DatasetError, FileNotFoundError, ValueError)


def _check_params(cfg):
    """``dataset.*`` and ``extract.*`` checked (their dataclasses), and the source the dataset allows."""
    ds = from_config(DatasetParams, cfg, "dataset")
    ex = from_config(ExtractParams, cfg, "extract")
    check_source(ds, ex)
    return ds.name, ds.on_error, ex.source, ex.subtraction(), ex.isolate_decoder, ex.decode_timeout


def _row(seq: Sequence, n, h, w, root: Path, empty: int) -> dict:
    video = ""
    if seq.video is not None:
        try:
            video = str(Path(seq.video).relative_to(root))
        except ValueError:
            video = str(seq.video)
    return {"sequence_id": seq.sequence_id, "subject": seq.subject, "activity": seq.activity,
            "environment": seq.environment, "repetition": int(seq.repetition), "n_frames": int(n),
            "height": int(h), "width": int(w), "fps": float(seq.fps), "video": video,
            "start_frame": int(seq.start), "empty_frames": int(empty)}


def _cut(seq: Sequence, frames: np.ndarray, warnings: list) -> np.ndarray:
    """The sequence's frame range of a whole video's frames; a range starting past the end is an error,
    one ending past it is cut there (a line for ``warnings``: the client logs what its tasks found)."""
    n = len(frames)
    stop = n if seq.stop is None else seq.stop
    if seq.start >= n:
        raise DatasetError(f"{seq.video}: sequence {seq.sequence_id} starts at frame {seq.start + 1}, "
                           f"the video has {n} frames")
    if stop > n:
        warnings.append(f"{seq.video}: {seq.sequence_id} ends at frame {stop}, the video has {n} frames: cut there")
        stop = n
    return frames[seq.start:stop]


def _check_synthetic(seq: Sequence, frames: np.ndarray) -> None:
    ex = seq.extra
    if ex and (len(frames) != ex["n_frames"] or frames.shape[1:3] != (ex["height"], ex["width"])):
        raise DatasetError(f"{seq.video}: decoded {len(frames)} frames of {frames.shape[2]}x{frames.shape[1]}, "
                           f"the index says {ex['n_frames']} of {ex['width']}x{ex['height']}")


def run(cfg) -> None:
    from fqhma.compute import compute_params, executor

    name, on_error, source, params, isolate, timeout = _check_params(cfg)
    comp = compute_params(cfg)
    ds_cfg = OmegaConf.to_container(cfg.dataset, resolve=True)
    root = Path(ds_cfg["root"])
    skipped: list[dict] = []
    seqs = list_sequences(ds_cfg, source=source, problems=skipped if on_error == "skip" else None)
    for p in skipped:
        log.warning("skipped %s: %s", p["sequence_id"], p["reason"])
    if not seqs:
        raise DatasetError(f"{root}: no sequences of dataset {name!r} match the configuration")
    ids = [s.sequence_id for s in seqs]
    if len(set(ids)) != len(ids):
        raise DatasetError(f"{root}: duplicate sequence ids")
    rows: list[dict] = []

    def fail(group, err):
        if on_error == "fail":
            raise err
        for s in group:
            skipped.append({"sequence_id": s.sequence_id, "video": str(s.video or ""), "reason": str(err)})
        log.warning("skipped %s: %s", ", ".join(s.sequence_id for s in group), err)

    from_masks = [s for s in seqs if s.mask_file is not None]
    from_video = [s for s in seqs if s.mask_file is None]
    # one bar for the stage: official masks per sequence, videos per clip (then the repairs, once known)
    with atomic_dir(OUT_DIR) as tmp, progress(total=len(from_masks) + len({s.video for s in from_video}),
                                              desc="extract", unit="task") as bar:
        if from_masks:
            _from_masks(from_masks, root, tmp, rows, fail, bar)
        if from_video:
            try:
                with executor(comp, len({s.video for s in from_video})) as ex:
                    _from_video(from_video, root, params, isolate, timeout, tmp, rows, fail, ex, bar)
            finally:  # tasks run here (compute.n_jobs 1) left their decoder in this process
                while _DECODERS:
                    _DECODERS.popitem()[1].close()
        if not rows:
            raise DatasetError(f"{root}: every sequence failed; see the log (nothing written)")
        rows.sort(key=lambda r: r["sequence_id"])
        table = pa.Table.from_pylist(rows, schema=INDEX_SCHEMA)
        meta = dict(INDEX_SCHEMA.metadata)
        meta[b"source"] = source.encode()
        meta[b"sources"] = json.dumps(part_sources(ds_cfg, source)).encode()
        meta[b"dataset"] = name.encode()
        meta[b"params"] = json.dumps(params.as_dict()).encode()
        write_parquet(tmp / "index.parquet", table.replace_schema_metadata(meta))
        skipped.sort(key=lambda d: d["sequence_id"])  # (tasks finish in any order)
        write_json(SKIPPED, skipped)
    log.info("extract: %d sequences written to %s, %d skipped", len(rows), OUT_DIR, len(skipped))


def _from_masks(seqs, root, tmp, rows, fail, bar) -> None:
    files: OrderedDict[Path, list[Sequence]] = OrderedDict()
    for s in seqs:
        files.setdefault(Path(s.mask_file), []).append(s)
    for masks_file, group in files.items():
        _from_mask_file(masks_file, group, root, tmp, rows, fail, bar)


def _from_mask_file(masks_file: Path, seqs, root, tmp, rows, fail, bar) -> None:
    """Each sequence's official masks from ``masks_file``, checked, written with its index row."""
    if seqs[0].mask_key is None:  # a file per sequence, its true silhouettes (the synthetic set)
        read = _truth_reader(masks_file)
    else:
        read = _weizmann_reader(masks_file, load_weizmann_masks(masks_file, keys={s.mask_key for s in seqs}))
    for seq in seqs:
        try:
            m = read(seq)
            save_masks(tmp / f"{seq.sequence_id}.npz", m)
            rows.append(_row(seq, len(m), m.shape[1], m.shape[2], root, int((m.sum((1, 2)) == 0).sum())))
        except SEQUENCE_ERRORS as e:
            fail([seq], e)
        bar.update()


def _weizmann_reader(masks_file: Path, allm: dict):
    """A sequence's entry of Weizmann's ``original_masks``, checked against its video's frame count."""
    def read(seq):
        m = allm.get(seq.mask_key)
        if m is None:
            raise DatasetError(f"{masks_file}: no original_masks entry {seq.mask_key!r}")
        if seq.video is not None:
            hdr = avi_header(seq.video) if Path(seq.video).exists() else None
            n_video = (hdr or {}).get("total_frames")
            if n_video is not None and n_video != len(m):
                raise DatasetError(f"{seq.video}: has {n_video} frames, {masks_file} original_masks."
                                   f"{seq.mask_key} has {len(m)}: mask and video disagree")
        return m
    return read


def _truth_reader(masks_file: Path):
    """A synthetic sequence's true silhouettes, checked against its index row."""
    def read(seq):
        m = load_masks(masks_file)
        want = (seq.extra["n_frames"], seq.extra["height"], seq.extra["width"])
        if m.shape != want:
            raise DatasetError(f"{masks_file}: true silhouettes of shape {m.shape}, the index says "
                               f"{want} (frames, height, width)")
        return m
    return read


_DECODERS: dict = {}  # a worker's decoder, kept across its tasks (a fresh child per clip costs its start)


def _decoder(isolate, timeout) -> Decoder:
    key = (isolate, timeout)
    if key not in _DECODERS:
        import atexit

        _DECODERS[key] = dec = Decoder(isolate=isolate, timeout=timeout)
        atexit.register(dec.close)
    return _DECODERS[key]


def _subtract_clip(job):
    """Task: one clip -> background subtraction of each of its sequences (its own frame range: KTH's camera
    moves between the repetitions of a clip), each against its own median background, or with the
    ``donors`` backgrounds given per sequence (the repair). Returns ``(error, warnings, results)``:
    error, a sequence error of the whole clip (else None); results, per sequence ``(sequence_id,
    error)`` or ``(sequence_id, packed masks, frames shape, empty frames, background uint8, motion span,
    donors used)``."""
    video, group, params, isolate, timeout, donors = job
    warnings: list[str] = []
    try:
        frames = _decoder(isolate, timeout).read(video)
        if group[0].extra and donors is None:
            _check_synthetic(group[0], frames)
        parts = {s.sequence_id: _cut(s, frames, warnings) for s in group}  # all ranges checked first
    except SEQUENCE_ERRORS as e:
        return e, warnings, []
    out = []
    for s in group:
        try:
            d = None if donors is None else donors[s.sequence_id]
            masks, info = extract_silhouettes(parts[s.sequence_id], params, **({} if d is None else {"donors": d}))
            if info.get("in_place") and d is None:
                warnings.append(f"{s.sequence_id}: the person stays in place ({100 * info['never_free']:.0f} % of "
                                "the cover never free): background from the video alone unless donors repair it")
            out.append((s.sequence_id, pack_masks(masks, s.sequence_id), frames.shape,
                        int((masks.sum((1, 2)) == 0).sum()),
                        np.clip(info["background"], 0, 255).astype(np.uint8), motion_span(masks),
                        bool(info.get("donors_used"))))
        except SEQUENCE_ERRORS as e:
            out.append((s.sequence_id, e))
    return None, warnings, out


def _from_video(seqs, root, params, isolate, timeout, tmp, rows, fail, ex, bar) -> None:
    """Background subtraction per sequence, a task per clip (a person in place gets a background from
    his own video, ``extract.inplace``); then a second pass that repairs the backgrounds of people who
    stay in place with donors of the same scene where it has them."""
    by_video: OrderedDict[Path, list[Sequence]] = OrderedDict()
    for s in seqs:
        if s.video is None:
            fail([s], FileNotFoundError(f"{root}: no video for sequence {s.sequence_id}"))
            continue
        by_video.setdefault(Path(s.video), []).append(s)
    groups = list(by_video.values())
    by_id = {s.sequence_id: s for s in seqs}
    done: dict[str, tuple] = {}  # sequence_id -> (median background uint8, motion span, scene, index row)

    def results(jobs):
        """The jobs' sequence results as they arrive: masks written, failures reported."""
        for i, (err, warnings, out) in ex.imap_unordered(_subtract_clip, jobs):
            for w in warnings:
                log.warning("%s", w)
            bar.update()
            if err is not None:
                fail(jobs[i][1], err)
                yield from ((s, None) for s in jobs[i][1])
                continue
            for r in out:
                s = by_id[r[0]]
                if len(r) == 2:
                    fail([s], r[1])
                    yield s, None
                    continue
                _, packed, shape, empty, background, span, used = r
                if jobs[i][5] is not None and not used:
                    continue
                write_npz(tmp / f"{s.sequence_id}.npz", **packed)
                yield s, (background, span, _row(s, int(packed["shape"][0]), shape[1], shape[2], root, empty))

    # pass 1: every sequence against its own median background
    jobs = [(str(Path(g[0].video).resolve()), g, params, isolate, timeout, None) for g in groups]
    for s, r in results(jobs):
        if r is not None:
            done[s.sequence_id] = (r[0], r[1], s.scene, r[2])
    # pass 2: a person who stays in place is part of his own median; repair it with the backgrounds
    # of donor sequences of the same scene in which the person crosses the field
    need = {sid for sid, (_, span, _, _) in done.items() if span < params.donor_min_span}
    jobs = []
    if params.donors > 0 and need:
        for g in groups:
            donors = {}
            for s in g:
                if s.sequence_id not in need:
                    continue
                ds = sorted(((d[1], d[0]) for sid2, d in done.items()
                             if sid2 != s.sequence_id and d[2] == s.scene and d[1] >= params.donor_min_span),
                            key=lambda x: -x[0])
                if ds:
                    donors[s.sequence_id] = [b for _, b in ds[:params.donors]]
            if donors:
                todo = [s for s in g if s.sequence_id in donors]
                jobs.append((str(Path(g[0].video).resolve()), todo, params, isolate, timeout, donors))
    bar.total += len(jobs)
    bar.refresh()
    for s, r in results(jobs):
        if r is None:
            done.pop(s.sequence_id, None)
            (tmp / f"{s.sequence_id}.npz").unlink(missing_ok=True)
        else:
            done[s.sequence_id] = done[s.sequence_id][:3] + (r[2],)
    rows.extend(d[3] for d in done.values())


if __name__ == "__main__":
    main(run)
