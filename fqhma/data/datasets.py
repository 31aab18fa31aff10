"""The datasets of Sec. III-A as lists of sequence records: Weizmann (S2), KTH (S1) and the synthetic set.

``list_sequences(dataset_cfg) -> list[Sequence]`` with ``dataset_cfg`` a plain mapping (the ``dataset``
group of the configuration): ``name`` (``synthetic`` | ``weizmann`` | ``kth``), ``root`` and the keys of
that dataset (see ``conf/dataset/<name>.yaml``). A record names the video file (or None), the frame
range of the sequence inside it and, for Weizmann, the key of its official mask array.

A *combined* dataset (the paper's S3: KTH plus Weizmann, ``conf/dataset/kth_weizmann.yaml``) has
``parts``, a mapping ``dataset name -> sub-folder of root``: each part is listed by its own loader
with the shared keys (``masks_file`` is read by the Weizmann part, ``scenarios``, ``sequences_file``...
by the KTH part; ``activities`` keeps in each part the names it knows), then its ``sequence_id`` and
``subject`` are prefixed ``<part>_`` so that no person is shared between datasets; environments stay
the parts' own (KTH scenario ``d1``..``d4``, ``weizmann``).

Activity names: Weizmann's own (``bend``, ``jack``, ``jump``, ``pjump``, ``run``, ``side``, ``skip``,
``walk``, ``wave1``, ``wave2``); KTH's are mapped by ``activity_names`` (default ``walking -> walk``,
``jogging -> jog``, ``running -> run``, ``boxing -> box``, ``handwaving -> handwave``,
``handclapping -> handclap``) so that the protocol sets share the synthetic set's vocabulary.
"""
from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from fqhma.config import BOOLEAN, MAPPING, TEXT, Spec, check_fields, invalid, names, one_of, param

DATASETS = ("synthetic", "weizmann", "kth")
#: datasets that ship official silhouettes (``extract.source=masks``): Weizmann's, and the synthetic
#: set's true silhouettes (the rendered body without its cast shadow)
WITH_MASKS = ("weizmann", "synthetic")
WEIZMANN_ACTIONS = ("bend", "jack", "jump", "pjump", "run", "side", "skip", "walk", "wave1", "wave2")
KTH_ACTIONS = ("boxing", "handclapping", "handwaving", "jogging", "running", "walking")
KTH_ACTIVITY_NAMES = {"walking": "walk", "jogging": "jog", "running": "run", "boxing": "box",
                      "handwaving": "handwave", "handclapping": "handclap"}


class DatasetError(ValueError):
    """The dataset on disk does not match what its configuration says; the message names the file."""


@dataclass(frozen=True)
class Sequence:
    """One sequence: where its frames are and its labels.

    ``start``/``stop``: 0-based half-open frame range inside ``video`` (``stop`` None = to the end).
    ``scene``: sequences of one scene share a camera set-up (background repair may borrow across them).
    ``mask_file``: the official mask file holding ``mask_key`` when the sequence's silhouettes are
    those masks (listed with source ``masks``), else None (silhouettes from ``video``).
    """

    sequence_id: str
    subject: str
    activity: str
    environment: str
    repetition: int
    video: Path | None
    start: int = 0
    stop: int | None = None
    fps: float = 25.0
    mask_key: str | None = None
    scene: str = ""
    mask_file: Path | None = None
    extra: dict = field(default_factory=dict, compare=False)


#: What a bad sequence does (``dataset.on_error``): stop the stage, or leave it out with its reason in
#: reports/skipped.json.
ON_ERROR = ("fail", "skip")


def _download_section(v) -> bool:
    return (isinstance(v, dict) and isinstance(v.get("base_url"), str) and "://" in v["base_url"]
            and set(v) <= {"base_url", "files", "timeout"}
            and isinstance(v.get("files"), list) and len(v["files"]) > 0
            and all(isinstance(f, str) and f and "/" not in f and not f.startswith(".") for f in v["files"])
            and (isinstance(v.get("timeout", 30.0), (int, float)) and not isinstance(v.get("timeout", 30.0), bool)
                 and v.get("timeout", 30.0) > 0))


DOWNLOAD = Spec(_download_section, "null or {base_url: a URL, files: [plain file names], timeout: seconds > 0 "
                                   "(optional, 30)} (a combined dataset: one such section, or null, per part)")


@dataclass(frozen=True)
class DatasetParams:
    """The ``dataset`` group: which dataset, where, and its own keys (meanings: conf/dataset/<name>.yaml).
    Keys that belong to one dataset only are null in the others; every file has every key.
    ``sets`` is checked as a mapping here and set by set by :class:`fqhma.evaluation.protocol.SetParams`."""

    GROUP: ClassVar[str] = "dataset"

    sets: dict = param(spec=Spec(lambda v: isinstance(v, dict) and len(v) >= 1, "a non-empty mapping of protocol sets"))
    name: str = param("synthetic", TEXT)
    root: str = param("data/synthetic", TEXT)
    on_error: str = param("fail", one_of(ON_ERROR))
    masks_file: str | None = param(None, TEXT.or_null())
    activities: tuple | None = param(None, names(what="activity names").or_null(" (all found)"))
    scenarios: tuple | None = param(None, names(what="scenario names").or_null(" (all)"))
    default_scenario: str | None = param(None, TEXT.or_null())
    sequences_file: str | None = param(None, TEXT.or_null())
    whole_clips: bool = param(False, BOOLEAN)
    activity_names: dict | None = param(None, MAPPING.or_null())
    parts: dict | None = param(None, MAPPING.or_null())
    download: dict | None = param(None, Spec(lambda v: v is None or isinstance(v, dict), DOWNLOAD.allowed))

    def __post_init__(self):
        check_fields(self)
        if self.parts is None:
            if self.name not in DATASETS:
                raise invalid("dataset.name", self.name, " | ".join(DATASETS) + " (or a combined dataset with parts)")
            self._check_download("dataset.download", self.download)
        else:
            try:
                dataset_parts({"name": self.name, "parts": self.parts})
            except DatasetError as e:
                raise invalid("dataset.parts", self.parts, f"a mapping dataset name -> sub-folder of root ({e})") from None
            d = self.download or {}
            if not set(d) <= set(self.parts):
                raise invalid("dataset.download", self.download, f"null or a section per part of {sorted(self.parts)}")
            for part, sec in d.items():
                self._check_download(f"dataset.download.{part}", sec)

    @staticmethod
    def _check_download(key, sec):
        if sec is not None and not DOWNLOAD(sec):
            raise invalid(key, sec, DOWNLOAD.allowed)


def check_source(ds: DatasetParams, extract) -> None:
    """``extract.source: masks`` only for a dataset with official silhouettes (a part of it, if combined)."""
    try:
        part_sources({"name": ds.name, "parts": ds.parts}, extract.source)
    except DatasetError:
        raise invalid("extract.source", extract.source, f"video (dataset {ds.name!r} has no official masks)") from None


def list_sequences(dataset_cfg: dict, source: str = "video", problems: list | None = None) -> list[Sequence]:
    """The sequences of the dataset ``dataset_cfg['name']`` under ``dataset_cfg['root']``.

    ``source``: ``video`` lists the videos found; ``masks`` lists the entries of Weizmann's official
    mask file, with their video when it is present, or the synthetic set's true silhouettes. For a combined dataset (``parts``),
    ``masks`` applies to the parts that have official masks, the others are listed from video
    (:func:`part_sources`). ``problems``: None raises DatasetError at a clip that breaks its dataset's
    listing (KTH's ``00sequences.txt``, :func:`_kth`); a list receives one ``{sequence_id, video,
    reason}`` per such clip instead, and the clip is left out (``dataset.on_error: skip``).
    """
    cfg = dict(dataset_cfg)
    cfg["_problems"] = problems
    if source not in ("video", "masks"):
        raise DatasetError(f"source must be 'video' or 'masks', not {source!r}")
    if cfg.get("parts") is not None:
        return _combined(cfg, source)
    part_sources(cfg, source)  # masks only from a dataset that ships them (the one rule, WITH_MASKS)
    cfg["_source"] = source
    name = cfg.get("name")
    root = _dataset_root(cfg)
    if name == "synthetic":
        return _synthetic(root, cfg)
    if name == "weizmann":
        return _weizmann(root, cfg)
    if name == "kth":
        return _kth(root, cfg)
    raise DatasetError(f"unknown dataset name {name!r}: expected synthetic, weizmann or kth")


def _filter_activities(seqs, cfg, known, where):
    acts = cfg.get("activities")
    if acts is None:
        return seqs
    unknown = sorted(set(acts) - set(known))
    if unknown:
        raise DatasetError(f"{where}: unknown activity name(s) {unknown} in dataset.activities; "
                           f"known: {sorted(known)}")
    return [s for s in seqs if s.activity in set(acts)]


# ---------------------------------------------------------------------------------------------------
# combined datasets (S3)


def dataset_parts(dataset_cfg: dict) -> dict[str, str] | None:
    """``parts`` of a combined dataset validated (``{dataset name: sub-folder of root}``), None if absent.

    Part names are single datasets of :data:`DATASETS`; folders are distinct relative paths without
    ``..`` (the dataset's files stay under ``root``, which DVC tracks).
    """
    parts = dataset_cfg.get("parts")
    if parts is None:
        return None
    where = f"dataset {dataset_cfg.get('name')!r}: parts"
    if not isinstance(parts, dict) or not parts:
        raise DatasetError(f"{where} must be a non-empty mapping dataset name -> sub-folder, not {parts!r}")
    if dataset_cfg.get("name") in DATASETS:
        raise DatasetError(f"{where}: a combined dataset needs its own name, not {dataset_cfg.get('name')!r}")
    out = {}
    for part, folder in parts.items():
        if part not in DATASETS:
            raise DatasetError(f"{where}: unknown part {part!r}; known datasets: {list(DATASETS)}")
        if not isinstance(folder, str) or not folder or Path(folder).is_absolute() or ".." in Path(folder).parts:
            raise DatasetError(f"{where}.{part} = {folder!r}: expected a sub-folder name relative to root")
        out[str(part)] = folder
    if len({Path(f) for f in out.values()}) != len(out):
        raise DatasetError(f"{where}: two parts share a folder ({out})")
    return out


def part_sources(dataset_cfg: dict, source: str) -> dict[str, str]:
    """The silhouette source of every part (a single dataset is one part named after it).

    ``video``: every part from video. ``masks``: the official masks for the parts whose dataset ships
    them (:data:`WITH_MASKS`: Weizmann, the synthetic set), video for the others (KTH has none); an
    error if no part has masks.
    """
    if source not in ("video", "masks"):
        raise DatasetError(f"source must be 'video' or 'masks', not {source!r}")
    parts = dataset_parts(dataset_cfg) or {str(dataset_cfg.get("name")): ""}
    out = {p: ("masks" if source == "masks" and p in WITH_MASKS else "video") for p in parts}
    if source == "masks" and "masks" not in out.values():
        raise DatasetError(f"dataset {dataset_cfg.get('name')!r} has no official silhouettes: "
                           "use extract.source=video")
    return out


def _known_activities(part: str, cfg: dict, seqs) -> set:
    if part == "weizmann":
        return set(WEIZMANN_ACTIONS)
    if part == "kth":
        return set({**KTH_ACTIVITY_NAMES, **(cfg.get("activity_names") or {})}.values())
    return {s.activity for s in seqs}


def _dataset_root(cfg: dict) -> Path:
    """The existing folder ``dataset.root``; a clear error when it is missing."""
    if "root" not in cfg:
        raise DatasetError("dataset config has no 'root'")
    root = Path(cfg["root"])
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: dataset root of {cfg.get('name')!r} not found (set dataset.root, "
                                "or run the download stage)")
    return root


def _combined(cfg: dict, source: str) -> list[Sequence]:
    import dataclasses

    parts = dataset_parts(cfg)
    sources = part_sources(cfg, source)
    root = _dataset_root(cfg)
    acts = cfg.get("activities")
    known, listed = set(), {}
    for part, folder in parts.items():
        # every part's own keys keep their meaning; `activities` is applied below, per part
        sub = dict(cfg, name=part, root=str(root / folder), parts=None, activities=None, _wanted=acts)
        found = None if cfg.get("_problems") is None else []
        if not (root / folder).is_dir():
            raise FileNotFoundError(f"{root / folder}: folder of part {part!r} of dataset {cfg.get('name')!r} "
                                    f"not found (set dataset.parts.{part} to its sub-folder of {root})")
        listed[part] = list_sequences(sub, source=sources[part], problems=found)
        for pr in found or ():
            cfg["_problems"].append(dict(pr, sequence_id=f"{part}_{pr['sequence_id']}"))
        known |= _known_activities(part, cfg, listed[part])
    unknown = sorted(set(acts or ()) - known)
    if unknown:
        raise DatasetError(f"{root}: unknown activity name(s) {unknown} in dataset.activities; "
                           f"known: {sorted(known)}")
    out = []
    for part, seqs in listed.items():
        if acts is not None:
            seqs = [s for s in seqs if s.activity in set(acts)]
            if not seqs:
                raise DatasetError(f"{root / parts[part]}: part {part!r} has no sequences of the activities "
                                   f"{list(acts)}")
        out += [dataclasses.replace(s, sequence_id=f"{part}_{s.sequence_id}", subject=f"{part}_{s.subject}",
                                    scene=f"{part}/{s.scene}") for s in seqs]
    return out


# ---------------------------------------------------------------------------------------------------
# synthetic

SYNTHETIC_COLUMNS = ("sequence_id", "subject", "activity", "environment", "repetition", "n_frames",
                     "height", "width", "fps", "video")


def _synthetic(root: Path, cfg) -> list[Sequence]:
    import pyarrow.parquet as pq

    index = root / "index.parquet"
    if not index.exists():
        raise FileNotFoundError(f"{index}: synthetic index not found (run the synthesize stage)")
    try:
        table = pq.read_table(index)
    except Exception as e:
        raise DatasetError(f"{index}: unreadable parquet ({e})") from None
    missing = [c for c in SYNTHETIC_COLUMNS if c not in table.column_names]
    if missing:
        raise DatasetError(f"{index}: missing column(s) {missing}")
    truth = cfg.get("_source") == "masks"
    if truth and "masks" not in table.column_names:
        raise DatasetError(f"{index}: no 'masks' column (the true silhouettes; run the synthesize stage again)")
    rows = table.select(list(SYNTHETIC_COLUMNS) + (["masks"] if truth else [])).to_pylist()
    if truth and not all(r["masks"] for r in rows):
        raise DatasetError(f"{index}: no true silhouettes written (synthetic.masks is false); "
                           "use extract.source=video")
    ids = [r["sequence_id"] for r in rows]
    if len(set(ids)) != len(ids):
        raise DatasetError(f"{index}: duplicate sequence_id values")
    out = []
    for r in rows:
        out.append(Sequence(sequence_id=str(r["sequence_id"]), subject=str(r["subject"]),
                            activity=str(r["activity"]), environment=str(r["environment"]),
                            repetition=int(r["repetition"]), video=root / str(r["video"]), start=0,
                            stop=int(r["n_frames"]), fps=float(r["fps"]), scene=f"synthetic-{r['environment']}",
                            extra={"n_frames": int(r["n_frames"]), "height": int(r["height"]),
                                   "width": int(r["width"])},
                            mask_file=root / str(r["masks"]) if truth else None))
    return _filter_activities(out, cfg, {s.activity for s in out}, str(index))


# ---------------------------------------------------------------------------------------------------
# Weizmann


def parse_weizmann_name(stem: str, where: str = "") -> tuple[str, str, int]:
    """``daria_walk`` -> (daria, walk, 1); ``lena_walk2`` -> (lena, walk, 2); ``ido_wave1`` -> (ido, wave1, 1)."""
    m = re.fullmatch(r"([a-z]+)_([a-z]+[0-9]?)", stem.lower())
    if not m:
        raise DatasetError(f"{where or stem}: not a Weizmann sequence name <subject>_<action>[<n>]")
    subject, rest = m.groups()
    if rest in WEIZMANN_ACTIONS:
        return subject, rest, 1
    if rest[-1].isdigit() and rest[:-1] in WEIZMANN_ACTIONS:
        return subject, rest[:-1], int(rest[-1])
    raise DatasetError(f"{where or stem}: unknown Weizmann action {rest!r}; known: {list(WEIZMANN_ACTIONS)}")


def load_weizmann_masks(path, keys=None) -> dict:
    """``original_masks`` of the official ``classification_masks.mat`` -> {name: bool (T, H, W)}.

    The file stores uint8 0/1 arrays (rows, cols, frames); they are returned frames first. Errors name
    the file: unreadable, no ``original_masks``, an entry that is not a 3-D 0/1 array.
    """
    import numpy as np

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: Weizmann mask file not found")
    st = path.stat()
    om = _read_original_masks(str(path), st.st_mtime_ns, st.st_size)
    rec = om.reshape(-1)[0]
    out = {}
    for name in om.dtype.names:
        if keys is not None and name not in keys:
            continue
        a = np.asarray(rec[name])
        if a.ndim != 3 or a.shape[0] < 8 or a.shape[1] < 8 or a.shape[2] < 1:
            raise DatasetError(f"{path}: original_masks.{name} has shape {a.shape}, expected rows x cols x frames")
        if a.dtype.kind not in "biuf" or (a.dtype.kind == "f" and not np.isin(np.unique(a), (0, 1)).all()):
            raise DatasetError(f"{path}: original_masks.{name} is not a 0/1 array (dtype {a.dtype})")
        out[name] = np.ascontiguousarray(np.moveaxis(a != 0, 2, 0))
    return out


def weizmann_mask_names(path) -> list[str]:
    """Field names of ``original_masks`` (validated as :func:`load_weizmann_masks` does)."""
    return sorted(load_weizmann_masks(path).keys())


@functools.lru_cache(maxsize=2)
def _read_original_masks(path: str, mtime_ns: int, size: int):
    """The raw ``original_masks`` struct (cached per file version: listing and loading read it once)."""
    import scipy.io as sio

    try:
        mat = sio.loadmat(path, variable_names=["original_masks"])
    except Exception as e:
        raise DatasetError(f"{path}: unreadable MATLAB file ({type(e).__name__}: {e})") from None
    if "original_masks" not in mat:
        try:
            found = [v[0] for v in sio.whosmat(path)]
        except Exception:
            found = []
        raise DatasetError(f"{path}: unreadable or not the official file: no variable 'original_masks' "
                           f"(variables readable: {found}; truncated or a different file?)")
    om = mat["original_masks"]
    if om.dtype.names is None or om.size != 1:
        raise DatasetError(f"{path}: 'original_masks' is not a MATLAB struct")
    om.setflags(write=False)
    return om


def _weizmann(root: Path, cfg) -> list[Sequence]:
    source = cfg.get("_source", "video")
    masks_file = root / (cfg.get("masks_file") or "classification_masks.mat")
    videos = {}
    for p in sorted(root.rglob("*")):
        if p.suffix.lower() == ".avi" and p.is_file():
            stem = p.stem.lower()
            if stem in videos:
                raise DatasetError(f"{p}: duplicate Weizmann video for {stem!r} (also {videos[stem]})")
            videos[stem] = p
    if source == "masks":
        names = weizmann_mask_names(masks_file)
    else:
        names = sorted(videos)
        if not names:
            raise FileNotFoundError(f"{root}: no Weizmann videos (*.avi) found, flat or in <action>/ folders")
    out = []
    for stem in names:
        where = str(videos.get(stem, masks_file))
        subject, action, rep = parse_weizmann_name(stem, where)
        out.append(Sequence(sequence_id=stem, subject=subject, activity=action, environment="weizmann",
                            repetition=rep, video=videos.get(stem), fps=25.0, mask_key=stem, scene="weizmann",
                            mask_file=masks_file if source == "masks" else None))
    return _filter_activities(out, cfg, WEIZMANN_ACTIONS, str(root))


# ---------------------------------------------------------------------------------------------------
# KTH

_KTH_RE = re.compile(r"person(\d+)_([a-z]+?)(?:_(d\d))?(?:_uncomp)?")


def parse_kth_name(stem: str, default_scenario: str = "d1", where: str = "") -> tuple[str, str, str]:
    """``person01_walking_d1_uncomp`` -> (person01, walking, d1); a missing scenario -> ``default_scenario``."""
    m = _KTH_RE.fullmatch(stem.lower())
    if not m:
        raise DatasetError(f"{where or stem}: not a KTH clip name person<NN>_<action>_d<K>[_uncomp]")
    num, action, scen = m.groups()
    if action not in KTH_ACTIONS:
        raise DatasetError(f"{where or stem}: unknown KTH action {action!r}; known: {list(KTH_ACTIONS)}")
    return f"person{int(num):02d}", action, scen or default_scenario


def parse_kth_sequences(path, with_lines: bool = False):
    """The official ``00sequences.txt``: {``person01_walking_d1``: [(start, stop), ...] 0-based half-open}.

    Lines ``<clip>  frames  a-b, c-d, ...`` (1-based inclusive, CRLF or LF); ``*missing*`` clips map to
    an empty list, a clip listed without any range to None; other lines (the header text) are ignored.
    Malformed ranges and a clip listed twice raise DatasetError. ``with_lines``: also
    ``{clip: line number}``.
    """
    path = Path(path)
    out, where = {}, {}
    for ln, line in enumerate(path.read_text(encoding="latin-1").splitlines(), 1):
        line = line.strip()
        m = re.match(r"(person\d+_[a-z]+_d\d)(?:\s+(.*))?$", line)
        if not m:
            continue
        key, rest = m.group(1).lower(), (m.group(2) or "").strip()
        if key in out:
            raise DatasetError(f"{path}:{ln}: clip {key} is listed twice (also line {where[key]})")
        where[key] = ln
        if "*missing*" in rest:
            out[key] = []
            continue
        rest = re.sub(r"^frames\s*", "", rest)
        ranges = []
        for part in rest.split(","):
            part = part.strip()
            if not part:
                continue
            r = re.fullmatch(r"(\d+)\s*-\s*(\d+)", part)
            if not r:
                raise DatasetError(f"{path}:{ln}: malformed frame range {part!r} for {key}")
            a, b = int(r.group(1)), int(r.group(2))
            if a < 1 or b < a:
                raise DatasetError(f"{path}:{ln}: empty or negative frame range {part!r} for {key}")
            ranges.append((a - 1, b))
        out[key] = ranges or None
    return (out, where) if with_lines else out


def _kth_listing(root: Path, cfg, clips: dict, wanted) -> dict:
    """``{clip key: [(start, stop), ...]}`` for the clips of ``clips`` (key -> path), from the
    sequences file; ``dataset.whole_clips`` gives each clip one range, the whole clip, instead.

    The file is a contract: without it (and without whole_clips) the dataset is an error; a listed clip
    without ranges, a clip without a line and a line (of a wanted activity and scenario: ``wanted(key)``)
    without a clip are each a problem, raised or, with ``cfg['_problems']`` a list, recorded there and
    the clip left out. A clip listed as ``*missing*`` is not part of the dataset.
    """
    if cfg.get("whole_clips"):
        return {key: [(0, None)] for key in clips}
    name = cfg.get("sequences_file") or "00sequences.txt"
    seq_file = root / name
    if not seq_file.is_file():
        raise DatasetError(f"{seq_file}: no sequences file; KTH clips are cut into their repetitions by it "
                           "(set dataset.sequences_file to its name, or dataset.whole_clips: true to take "
                           "each clip as one sequence)")
    listed, lines = parse_kth_sequences(seq_file, with_lines=True)
    problems = cfg.get("_problems")
    out = {}

    def problem(key, video, reason):
        if problems is None:
            raise DatasetError(reason)
        problems.append({"sequence_id": key, "video": str(video or ""), "reason": reason})

    for key, p in clips.items():
        if key not in listed:
            problem(key, p, f"{p}: clip {key} has no line in {seq_file} (a misspelled or missing line?)")
        elif listed[key] is None:
            problem(key, p, f"{seq_file}:{lines[key]}: clip {key} is listed without frame ranges")
        elif listed[key]:
            out[key] = listed[key]
    for key in sorted(set(listed) - set(clips)):
        if listed[key] != [] and (wanted(key) or key.split("_")[1] not in KTH_ACTIONS):
            problem(key, None, f"{seq_file}:{lines[key]}: no clip {key} under {root} (a misspelled name, or a "
                               "clip not copied: dataset.on_error: skip leaves it out with a record)")
    return out


def _kth(root: Path, cfg) -> list[Sequence]:
    default_scen = cfg.get("default_scenario", "d1")
    names = dict(KTH_ACTIVITY_NAMES)
    names.update(cfg.get("activity_names") or {})
    scenarios = cfg.get("scenarios")
    clips = {}
    for p in sorted(root.rglob("*")):
        if p.suffix.lower() != ".avi" or not p.is_file():
            continue
        person, action, scen = parse_kth_name(p.stem, default_scen, str(p))
        key = f"{person}_{action}_{scen}"
        if key in clips:
            raise DatasetError(f"{p}: duplicate KTH clip {key} (also {clips[key]})")
        clips[key] = p
    if not clips:
        raise FileNotFoundError(f"{root}: no KTH clips (person<NN>_<action>_d<K>[_uncomp].avi) found")
    known = set(names.values())
    acts = cfg.get("activities")
    if acts is not None:
        unknown = sorted(set(acts) - known)
        if unknown:
            raise DatasetError(f"{root}: unknown activity name(s) {unknown} in dataset.activities; "
                               f"known: {sorted(known)}")

    wanted_acts = cfg.get("_wanted", acts)  # (a combined dataset's parts: the dataset's activities)

    def wanted(key):
        _, action, scen = key.split("_")
        return ((scenarios is None or scen in scenarios)
                and (wanted_acts is None or names.get(action) in wanted_acts))

    ranges = _kth_listing(root, cfg, {k: p for k, p in clips.items() if wanted(k)}, wanted)
    out = []
    for key, p in sorted(clips.items()):
        person, action, scen = key.split("_")
        activity = names[action]
        for i, (a, b) in enumerate(ranges.get(key, ()), 1):
            out.append(Sequence(sequence_id=f"{key}_{i}", subject=person, activity=activity, environment=scen,
                                repetition=i, video=p, start=a, stop=b, fps=25.0, scene=key))
    return out
