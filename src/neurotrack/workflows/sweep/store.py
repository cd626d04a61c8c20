"""A sweep's directory: manifest, one Parquet file per finished chunk, the final table, a lock.

    OUT/sweep.json               the manifest (what the sweep is)
    OUT/chunks/chunk-NNNNN.parquet   the rows of chunk N, written to a temporary name and renamed, so
                                 a file that exists is complete: a killed sweep loses only the chunks
                                 in flight, and a rerun skips every file on disk without rewriting it
    OUT/runs.parquet, runs.csv   every row, sorted by sample (columns: ``workflows.sweep.rows``)
    OUT/.lock                    held (flock) while a sweep writes here; removed when it ends

Every chunk file carries, in its Parquet key-value metadata, its chunk index, its sample indices, a
SHA-256 of its rows (``CHUNK_KEY``) and the sweep's manifest (``MANIFEST_KEY``). A resume checks each
file against them (``check_chunk``) and recomputes, alone, one that was renamed, edited, truncated or
copied from another sweep; a lost or damaged ``sweep.json`` is rebuilt from the chunks' manifests
(``manifest_from_chunks``), so no finished chunk has to be deleted to recover a directory.

Two sweeps cannot write one directory at once: the second gets a clear error.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from neurotrack.infra.errors import ConfigError, NeurotrackError
from neurotrack.infra.outdir import make_dirs, remove_made
from neurotrack.services.manifest import SweepManifest
from neurotrack.workflows.sweep.rows import SAMPLE

CHUNK_KEY = b"neurotrack.sweep.chunk"         # {"chunk": N, "samples": [...], "rows_sha256": "..."}
MANIFEST_KEY = b"neurotrack.sweep.manifest"   # the sweep's manifest JSON, as in sweep.json
LOCK_TRIES = 5


class SweepStore:
    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.chunks = self.out / "chunks"
        self.manifest_path = self.out / "sweep.json"

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold ``OUT/.lock`` for the block; on exit it is removed, and so are ``OUT`` and its parents when this
        call created them and nothing was written there (a sweep that failed to start leaves no trace)."""
        made = make_dirs(self.out)
        path = self.out / ".lock"
        try:
            fh = _take_lock(self.out, path)
        except BaseException:
            remove_made(made)
            raise
        try:
            yield
        finally:
            path.unlink(missing_ok=True)  # before the unlock: a writer waiting on this file sees it gone, retries
            fcntl.flock(fh, fcntl.LOCK_UN)
            fh.close()
            remove_made(made)  # only those left empty

    def read_manifest(self) -> SweepManifest | None:
        """``sweep.json``, None when there is none; a ConfigError when it cannot be read."""
        if not self.manifest_path.exists():
            return None
        return SweepManifest.read(self.manifest_path)

    def write_manifest(self, manifest: SweepManifest) -> None:
        atomic_write(self.manifest_path, lambda fh: fh.write(manifest.to_json().encode()))

    def chunk_path(self, index: int) -> Path:
        return self.chunks / f"chunk-{index:05d}.parquet"

    def chunk_files(self) -> list[Path]:
        return sorted(self.chunks.glob("chunk-*.parquet")) if self.chunks.is_dir() else []

    def manifest_from_chunks(self) -> SweepManifest | None:
        """The manifest most chunk files carry (ties: the lowest chunk's), None when none carries one: how a
        directory whose ``sweep.json`` is lost or damaged is recognised again."""
        found: Counter[str] = Counter()
        for path in self.chunk_files():
            text = _metadata(path).get(MANIFEST_KEY)
            if text is not None and _manifest_of(text) is not None:
                found[text.decode()] += 1
        if not found:
            return None
        return SweepManifest.from_dict(json.loads(found.most_common(1)[0][0]), "a chunk file's manifest")

    def done_chunks(self, manifest: SweepManifest) -> tuple[set[int], list[str]]:
        """The chunks whose file on disk is this sweep's, complete and unchanged, and one line for each file
        that is not (leftover temporaries are removed; a bad file is recomputed and replaced)."""
        if self.chunks.is_dir():
            for tmp in self.chunks.glob("*.tmp"):
                tmp.unlink()  # a writer killed before its rename; we hold the lock, so no one else writes
        done, problems = set(), []
        for c in range(manifest.n_chunks):
            path = self.chunk_path(c)
            if not path.exists():
                continue
            why = check_chunk(path, manifest, c)
            if why is None:
                done.add(c)
            else:
                problems.append(f"{path.name}: {why}; recomputing it")
        return done, problems

    def write_chunk(self, manifest: SweepManifest, index: int, rows: list[dict[str, Any]]) -> Path:
        """Chunk ``index``'s rows, with its sample indices, the rows' checksum and the manifest as metadata."""
        path = self.chunk_path(index)
        table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
        info = {"chunk": index, "samples": list(manifest.chunk_range(index)), "rows_sha256": rows_sha256(table)}
        meta = {**(table.schema.metadata or {}), CHUNK_KEY: json.dumps(info).encode(),
                MANIFEST_KEY: manifest.to_json().encode()}
        table = table.replace_schema_metadata(meta)
        atomic_write(path, lambda fh: pq.write_table(table, fh))
        return path

    def read_chunk(self, manifest: SweepManifest, index: int) -> pd.DataFrame | None:
        """Chunk ``index``'s rows when its file is there and passes ``check_chunk``, else None."""
        path = self.chunk_path(index)
        if not path.exists() or check_chunk(path, manifest, index) is not None:
            return None
        return pd.read_parquet(path)

    def read_rows(self, manifest: SweepManifest) -> pd.DataFrame:
        """Every chunk's rows, sorted by sample; an error if any sample is missing or duplicated."""
        frames = [pd.read_parquet(self.chunk_path(c)) for c in range(manifest.n_chunks)
                  if self.chunk_path(c).exists()]
        if not frames:
            raise NeurotrackError(f"{self.out}: no chunk files; rerun the sweep")
        df = pd.concat(frames, ignore_index=True).sort_values("sample", kind="stable").reset_index(drop=True)
        if df["sample"].tolist() != list(range(manifest.samples)):
            raise NeurotrackError(f"{self.out}: the chunk files do not hold samples 0..{manifest.samples - 1} "
                                  "exactly once; rerun the sweep to fill them in")
        return df

    def write_runs(self, df: pd.DataFrame) -> list[Path]:
        parquet, csv = self.out / "runs.parquet", self.out / "runs.csv"
        table = pa.Table.from_pandas(df, preserve_index=False)
        atomic_write(parquet, lambda fh: pq.write_table(table, fh))
        atomic_write(csv, lambda fh: fh.write(df.to_csv(index=False).encode()))
        return [parquet, csv]


def check_chunk(path: Path, manifest: SweepManifest, index: int) -> str | None:
    """Why the file at ``path`` is not chunk ``index`` of ``manifest`` as it was written (None: it is)."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        return f"cannot be read, truncated or corrupt ({_one_line(exc)})"
    meta = table.schema.metadata or {}
    info, theirs = _chunk_info(meta.get(CHUNK_KEY)), _manifest_of(meta.get(MANIFEST_KEY))
    if info is None or theirs is None:
        return "carries no sample indices, checksum or manifest (not written by this sweep)"
    diff = theirs.differences(manifest)
    if diff:
        return f"belongs to another sweep ({'; '.join(diff)})"
    want = list(manifest.chunk_range(index))
    if info["chunk"] != index or info["samples"] != want:
        return f"holds chunk {info['chunk']} ({_span(info['samples'])}), not chunk {index} ({_span(want)})"
    if info["rows_sha256"] != rows_sha256(table):
        return "its rows were changed after it was written"
    if SAMPLE not in table.column_names or table[SAMPLE].to_pylist() != want:
        return f"its rows are not {_span(want)}"
    return None


def rows_sha256(table: pa.Table) -> str:
    """SHA-256 of every column's name and values, in order. Floats enter as ``repr`` (exact: it round-trips,
    tells -0.0 from 0.0 and keeps NaN), so any edited value, row or column changes it."""
    h = hashlib.sha256()
    for name, column in zip(table.column_names, table.columns, strict=True):
        h.update(json.dumps([name, column.to_pylist()], default=str).encode())
        h.update(b"\n")
    return h.hexdigest()


def _chunk_info(raw: bytes | None) -> dict[str, Any] | None:
    """The chunk key's JSON when it has the expected fields and types, else None."""
    try:
        info = json.loads(raw) if raw is not None else None
    except ValueError:
        return None
    ok = (isinstance(info, dict) and isinstance(info.get("chunk"), int) and isinstance(info.get("samples"), list)
          and isinstance(info.get("rows_sha256"), str))
    return info if ok else None


def _manifest_of(raw: bytes | None) -> SweepManifest | None:
    try:
        return SweepManifest.from_dict(json.loads(raw)) if raw is not None else None
    except (ValueError, TypeError, AttributeError):  # ConfigError is a ValueError
        return None


def _metadata(path: Path) -> dict[bytes, bytes]:
    try:
        return pq.read_schema(path).metadata or {}
    except (OSError, pa.ArrowException):
        return {}


def _span(samples: list[int]) -> str:
    return "no samples" if not samples else f"samples {samples[0]}..{samples[-1]}"


def _one_line(exc: BaseException) -> str:
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= 120 else text[:117] + "..."


def _take_lock(out: Path, path: Path) -> IO[str]:
    """An open ``path``, flock-ed, that is still the file at ``path`` (another writer may have removed the one it
    opened just before letting it go); a ConfigError when another sweep holds it."""
    for _ in range(LOCK_TRIES):
        out.mkdir(parents=True, exist_ok=True)
        fh = open(path, "a")  # noqa: SIM115 - held for the lock's lifetime, closed by the caller
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.close()
            raise ConfigError(f"{out}: another sweep is writing this directory") from None
        with contextlib.suppress(FileNotFoundError):
            if os.stat(path).st_ino == os.fstat(fh.fileno()).st_ino:
                return fh
        fh.close()  # we locked a removed file: try the new one
    raise ConfigError(f"{out}: another sweep is starting or ending in this directory; try again")


def atomic_write(path: Path, write: Any) -> None:
    """Write through ``write(binary file)`` into ``path.tmp``, flush to disk, then rename over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        write(fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
