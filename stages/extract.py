"""Stage extract: the dataset at ``dataset.root`` -> foreground silhouettes (Sec. III-A).

Writes ``data/silhouettes/`` as a whole (``index.parquet`` + ``<sequence_id>.npz``, see
docs/architecture.md) and ``reports/skipped.json`` (sequences left out with ``dataset.on_error: skip``
and why; an empty list when none). ``extract.source``: ``video`` (background subtraction,
:mod:`fqhma.data.silhouettes`) or ``masks`` (Weizmann's official ``original_masks``). A combined dataset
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

from fqhma.data.datasets import (DATASETS, DatasetError, Sequence, dataset_parts, list_sequences,
                            load_weizmann_masks, part_sources)
from fqhma.io import atomic_dir, write_json, write_parquet
from fqhma.data.silhouettes import extract_silhouettes, motion_span, subtraction_params
from fqhma.io import save_masks
from fqhma.data.video import Decoder, VideoError, avi_header
from stages._common import ConfigError, main, progress, require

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
    parts = require(cfg, "dataset.parts", lambda v: v is None or len(v) >= 1,
                    "null, or a mapping dataset name -> sub-folder of dataset.root")
    if parts is None:
        name = require(cfg, "dataset.name", lambda v: v in DATASETS, f"one of {', '.join(DATASETS)}")
    else:
        name = require(cfg, "dataset.name", lambda v: isinstance(v, str) and v not in DATASETS and v != "",
                       "a name of its own for a combined dataset (not one of its parts)")
        ds = OmegaConf.to_container(cfg.dataset, resolve=True)
        try:
            dataset_parts(ds)
        except DatasetError as e:
            raise ConfigError(f"config key 'dataset.parts' = {ds['parts']!r} is invalid: {e}") from None
    require(cfg, "dataset.root", lambda v: isinstance(v, str) and v != "", "a folder path")
    on_error = require(cfg, "dataset.on_error", lambda v: v in ("fail", "skip"), "fail or skip")
    source = require(cfg, "extract.source", lambda v: v in ("video", "masks"), "video or masks")
    if source == "masks":
        try:
            part_sources(OmegaConf.to_container(cfg.dataset, resolve=True), source)
        except DatasetError:
            require(cfg, "extract.source", lambda v: False, f"video (dataset {name!r} has no official masks)")
    params, isolate, timeout = subtraction_params(cfg)
    return name, on_error, source, params, isolate, timeout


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


def _cut(seq: Sequence, frames: np.ndarray) -> np.ndarray:
    """The sequence's frame range of a whole video's frames; a range starting past the end is an error."""
    n = len(frames)
    stop = n if seq.stop is None else seq.stop
    if seq.start >= n:
        raise DatasetError(f"{seq.video}: sequence {seq.sequence_id} starts at frame {seq.start + 1}, "
                           f"the video has {n} frames")
    if stop > n:
        log.warning("%s: %s ends at frame %d, the video has %d frames: cut there", seq.video,
                    seq.sequence_id, stop, n)
        stop = n
    return frames[seq.start:stop]


def _check_synthetic(seq: Sequence, frames: np.ndarray) -> None:
    ex = seq.extra
    if ex and (len(frames) != ex["n_frames"] or frames.shape[1:3] != (ex["height"], ex["width"])):
        raise DatasetError(f"{seq.video}: decoded {len(frames)} frames of {frames.shape[2]}x{frames.shape[1]}, "
                           f"the index says {ex['n_frames']} of {ex['width']}x{ex['height']}")


def run(cfg) -> None:
    name, on_error, source, params, isolate, timeout = _check_params(cfg)
    ds_cfg = OmegaConf.to_container(cfg.dataset, resolve=True)
    root = Path(ds_cfg["root"])
    seqs = list_sequences(ds_cfg, source=source)
    if not seqs:
        raise DatasetError(f"{root}: no sequences of dataset {name!r} match the configuration")
    ids = [s.sequence_id for s in seqs]
    if len(set(ids)) != len(ids):
        raise DatasetError(f"{root}: duplicate sequence ids")
    skipped: list[dict] = []
    rows: list[dict] = []

    def fail(group, err):
        if on_error == "fail":
            raise err
        for s in group:
            skipped.append({"sequence_id": s.sequence_id, "video": str(s.video or ""), "reason": str(err)})
        log.warning("skipped %s: %s", ", ".join(s.sequence_id for s in group), err)

    with atomic_dir(OUT_DIR) as tmp:
        from_masks = [s for s in seqs if s.mask_file is not None]
        if from_masks:
            _from_masks(from_masks, root, tmp, rows, fail)
        from_video = [s for s in seqs if s.mask_file is None]
        if from_video:
            _from_video(from_video, root, params, isolate, timeout, tmp, rows, fail)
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
        write_json(SKIPPED, skipped)
    log.info("extract: %d sequences written to %s, %d skipped", len(rows), OUT_DIR, len(skipped))


def _from_masks(seqs, root, tmp, rows, fail) -> None:
    files: OrderedDict[Path, list[Sequence]] = OrderedDict()
    for s in seqs:
        files.setdefault(Path(s.mask_file), []).append(s)
    for masks_file, group in files.items():
        _from_mask_file(masks_file, group, root, tmp, rows, fail)


def _from_mask_file(masks_file: Path, seqs, root, tmp, rows, fail) -> None:
    allm = load_weizmann_masks(masks_file, keys={s.mask_key for s in seqs})
    for seq in progress(seqs, desc="masks"):
        try:
            m = allm.get(seq.mask_key)
            if m is None:
                raise DatasetError(f"{masks_file}: no original_masks entry {seq.mask_key!r}")
            if seq.video is not None:
                hdr = avi_header(seq.video) if Path(seq.video).exists() else None
                n_video = (hdr or {}).get("total_frames")
                if n_video is not None and n_video != len(m):
                    raise DatasetError(f"{seq.video}: has {n_video} frames, {masks_file} original_masks."
                                       f"{seq.mask_key} has {len(m)}: mask and video disagree")
            save_masks(tmp / f"{seq.sequence_id}.npz", m)
            rows.append(_row(seq, len(m), m.shape[1], m.shape[2], root, int((m.sum((1, 2)) == 0).sum())))
        except SEQUENCE_ERRORS as e:
            fail([seq], e)


def _from_video(seqs, root, params, isolate, timeout, tmp, rows, fail) -> None:
    """Background subtraction per sequence (its own frame range: KTH's camera moves between the
    repetitions of a clip; a person in place gets a background from his own video, ``extract.inplace``),
    then a second pass that repairs the backgrounds of people who stay in place with donors of the same
    scene where it has them."""
    by_video: OrderedDict[Path, list[Sequence]] = OrderedDict()
    for s in seqs:
        if s.video is None:
            fail([s], FileNotFoundError(f"{root}: no video for sequence {s.sequence_id}"))
            continue
        by_video.setdefault(Path(s.video), []).append(s)
    done: dict[str, tuple] = {}  # sequence_id -> (median background uint8, motion span, scene, index row)
    with Decoder(isolate=isolate, timeout=timeout) as dec:
        # pass 1: every sequence against its own median background
        for video, group in progress(list(by_video.items()), desc="extract"):
            try:
                frames = dec.read(video)
                if group[0].extra:
                    _check_synthetic(group[0], frames)
                parts = {s.sequence_id: _cut(s, frames) for s in group}  # all ranges checked first
            except SEQUENCE_ERRORS as e:
                fail(group, e)
                continue
            for s in group:
                try:
                    masks, info = extract_silhouettes(parts[s.sequence_id], params)
                    if info["in_place"]:  # (no donor yet: from the video alone; pass 2 may repair it)
                        log.info("%s: the person stays in place (%.0f %% of the cover never free): background "
                                 "re-estimated from the video alone", s.sequence_id, 100 * info["never_free"])
                    row = _write(s, masks, frames.shape, root, tmp)
                    done[s.sequence_id] = (np.clip(info["background"], 0, 255).astype(np.uint8),
                                           motion_span(masks), s.scene, row)
                except SEQUENCE_ERRORS as e:
                    fail([s], e)
        # pass 2: a person who stays in place is part of his own median; repair it with the backgrounds
        # of donor sequences of the same scene in which the person crosses the field
        need = {sid for sid, (_, span, _, _) in done.items() if span < params.donor_min_span}
        if params.donors > 0 and need:
            for video, group in progress(list(by_video.items()), desc="repair"):
                todo = [s for s in group if s.sequence_id in need]
                if not todo:
                    continue
                frames = None
                for s in todo:
                    donors = sorted(((d[1], d[0]) for sid2, d in done.items()
                                     if sid2 != s.sequence_id and d[2] == s.scene
                                     and d[1] >= params.donor_min_span), key=lambda x: -x[0])
                    if not donors:
                        continue
                    try:
                        if frames is None:
                            frames = dec.read(video)
                        masks, info = extract_silhouettes(_cut(s, frames), params,
                                                          donors=[b for _, b in donors[:params.donors]])
                        if info["donors_used"]:
                            row = _write(s, masks, frames.shape, root, tmp)
                            done[s.sequence_id] = done[s.sequence_id][:3] + (row,)
                    except SEQUENCE_ERRORS as e:
                        fail([s], e)
                        done.pop(s.sequence_id, None)
                        (tmp / f"{s.sequence_id}.npz").unlink(missing_ok=True)
    rows.extend(d[3] for d in done.values())


def _write(s: Sequence, masks, shape, root, tmp) -> dict:
    """Write one sequence's masks; returns its index row."""
    save_masks(tmp / f"{s.sequence_id}.npz", masks)
    return _row(s, len(masks), shape[1], shape[2], root, int((masks.sum((1, 2)) == 0).sum()))


if __name__ == "__main__":
    main(run)
