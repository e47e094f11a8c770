"""`marvel-sumo networks fetch`: download a catalog network, completely or not at all."""

from __future__ import annotations

import http.client
import shutil
import urllib.error
import urllib.request
from pathlib import Path

from marvel_sumo.children import staging_dir
from marvel_sumo.errors import MarvelError
from marvel_sumo.network.catalog import UPSTREAM, entry
from marvel_sumo.network.locate import user_data_dir
from marvel_sumo.network.road import load_network


def fetch_network(name: str, to: Path | None = None, base_url: str = UPSTREAM,
                  timeout: float = 60.0) -> Path:
    """Download network ``name`` into ``to/<name>`` (default: the user data folder).

    Files go to a temporary sibling folder, are read back as a network to validate them, and the
    folder is renamed into place only then: an interrupted or failed fetch leaves nothing behind.
    """
    try:
        item = entry(name)
    except KeyError as exc:
        raise MarvelError(str(exc.args[0])) from None
    target_root = Path(to) if to is not None else user_data_dir()
    target = target_root / item.name
    created = not target_root.exists()
    staging = staging_dir(target_root, item.name)  # stale ones of killed fetches are removed
    try:
        for file in item.files:
            url = f"{base_url.rstrip('/')}/{item.folder}/{file}"
            try:
                with urllib.request.urlopen(url, timeout=timeout) as response, \
                        open(staging / file, "wb") as out:
                    shutil.copyfileobj(response, out)
                    expected = response.headers.get("Content-Length")
                    if expected is not None and expected.isdigit() and \
                            out.tell() != int(expected):
                        raise MarvelError(f"fetching {item.name}: {url}: download cut short "
                                          f"({out.tell()} of {expected} bytes)")
            except urllib.error.HTTPError as exc:
                raise MarvelError(f"fetching {item.name}: {url}: HTTP {exc.code} {exc.reason}"
                                  ) from None
            except http.client.IncompleteRead as exc:
                raise MarvelError(f"fetching {item.name}: {url}: download cut short "
                                  f"({len(exc.partial)} bytes, {exc.expected} more expected)"
                                  ) from None
            except (urllib.error.URLError, OSError, http.client.HTTPException) as exc:
                raise MarvelError(f"fetching {item.name}: {url}: {getattr(exc, 'reason', exc)}"
                                  ) from None
        load_network(staging)
        if target.exists():
            shutil.rmtree(target)
        staging.rename(target)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
        if created and target_root.is_dir() and not any(target_root.iterdir()):
            target_root.rmdir()  # a failed fetch leaves nothing behind, not even the folder
    return target
