"""A sweep's directory: manifest, one Parquet file per finished chunk, the final table, a lock.

    OUT/sweep.json               the manifest (what the sweep is)
    OUT/chunks/chunk-NNNNN.parquet   the rows of chunk N, written to a temporary name and renamed, so
                                 a file that exists is complete: a killed sweep loses only the chunks
                                 in flight, and a rerun skips every file on disk without rewriting it
    OUT/runs.parquet, runs.csv   every row, sorted by sample (columns: ``workflows.sweep.rows``)
    OUT/.lock                    held (flock) while a sweep writes here; released when it dies

Two sweeps cannot write one directory at once: the second gets a clear error.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from neurotrack.errors import ConfigError, NeurotrackError
from neurotrack.workflows.sweep.manifest import SweepManifest


class SweepStore:
    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.chunks = self.out / "chunks"
        self.manifest_path = self.out / "sweep.json"

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        self.out.mkdir(parents=True, exist_ok=True)
        with open(self.out / ".lock", "a") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(f"{self.out}: another sweep is writing this directory") from None
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def read_manifest(self) -> SweepManifest | None:
        if not self.manifest_path.exists():
            if self.chunks.exists() and any(self.chunks.glob("chunk-*.parquet")):
                raise ConfigError(f"{self.out}: has chunk files but no sweep.json; delete it or use another --out")
            return None
        return SweepManifest.read(self.manifest_path)

    def write_manifest(self, manifest: SweepManifest) -> None:
        _atomic(self.manifest_path, lambda fh: fh.write(manifest.to_json().encode()))

    def chunk_path(self, index: int) -> Path:
        return self.chunks / f"chunk-{index:05d}.parquet"

    def done_chunks(self, manifest: SweepManifest) -> set[int]:
        """Chunks whose file is on disk with the right number of rows (leftover temporaries are removed)."""
        self.chunks.mkdir(parents=True, exist_ok=True)
        for tmp in self.chunks.glob("*.tmp"):
            tmp.unlink()  # a writer killed before its rename; we hold the lock, so no one else writes
        done = set()
        for c in range(manifest.n_chunks):
            path = self.chunk_path(c)
            if path.exists() and _num_rows(path) == len(manifest.chunk_range(c)):
                done.add(c)  # anything else (unreadable, wrong size) is computed again and replaced
        return done

    def write_chunk(self, index: int, rows: list[dict[str, Any]]) -> Path:
        path = self.chunk_path(index)
        table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
        _atomic(path, lambda fh: pq.write_table(table, fh))
        return path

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
        _atomic(parquet, lambda fh: pq.write_table(table, fh))
        _atomic(csv, lambda fh: fh.write(df.to_csv(index=False).encode()))
        return [parquet, csv]


def _num_rows(path: Path) -> int | None:
    try:
        return pq.read_metadata(path).num_rows
    except (OSError, pa.ArrowException):
        return None


def _atomic(path: Path, write: Any) -> None:
    """Write through ``write(binary file)`` into ``path.tmp``, flush to disk, then rename over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        write(fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
