"""MovingAI benchmark maps and scenarios (Sturtevant 2012): verified download.

:func:`fetch_movingai` gets ``.map`` and ``.map.scen`` files from a pinned commit of
the public hog2 repository (nathansttt/hog2, which carries the benchmark sets) into
``~/.cache/transpath/movingai`` (or ``$TRANSPATH_MOVINGAI_DIR``), checking each file's
sha256. That folder is where ``transpath evaluate-ood`` and the README's examples look
for maps given by name. Reading the files is :mod:`transpath.io.movingai`'s job.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from transpath.errors import TranspathError
from transpath.io.atomic import made_folder
from transpath.io.cache import user_cache_dir
from transpath.io.download import copy_verified, download_verified, fetch_folders, has_sha256

#: Public origin: hog2 at a pinned commit; ``{path}`` is ``maps/<set>/<name>.map`` or
#: ``scenarios/<set>/<name>.map.scen``.
MOVINGAI_URL = ("https://github.com/nathansttt/hog2/raw/"
                "70842df4bb970ebba86c2c252c7fe7f7212fe909/{path}")

#: name -> (benchmark set, sha256 of the .map, sha256 of the .map.scen)
MOVINGAI_FILES: dict[str, tuple[str, str, str]] = {
    "AR0011SR": ("bg512", "9ddd706e6334cc95525f8cb0a7f521fee0b24b9520ad50e18944b1216b0ce845",
                 "8aa85429979d80f9d63ebb119142f8076bc83c8d315db0cd4f9a6317fa800411"),
    "Berlin_1_256": ("cities",
                     "1e381d55ea4c69b9d6ffac00dc3d37e17d29384a002ae4175b190394e2a302c0",
                     "a1aef24c51a08cd5a9c900e71f9d9794386b76fd190b69743410e6a75bf5928e"),
    "Boston_0_256": ("cities",
                     "992299786882228ff5e27112e7422124912bffec42655bb5d2375f4fd9ba8102",
                     "8010f0208ae82616c4158b58fbdbe7e6aa48a6caff0556a9df7f94114d0a6e38"),
    "Paris_1_256": ("cities",
                    "8f21d8894691b31c0decf1043aacc1deede92554a5fd03ecc5f18da72dfd0c24",
                    "73a646a6ebcaa52249434a4c69b6089bc087ad0b1e0d2e91082ad58084229e09"),
    "arena": ("dao", "9887c3022fb76d8e2b49db4a54641e31df79607cf96c2a0ec362702808113d4d",
              "b631475cd551e2e5bb6d4585131197c13be27fcea18a19deb03c1ebf9fce2fc8"),
    "brc202d": ("dao", "ee4f1b89431452b6a07f7a56c6ca653edd7f9f9f32906ab8280fb1a76e4b8a24",
                "6452fc8facd55ceafed7ae5ce2f89a760a4972c635e9933cdc52ea9f3f70eea5"),
    "den001d": ("dao", "90b8eedb8ad09e3a898ee27e7413c0fce88b84193e61b97d0b60740a65ec354a",
                "633b82d3726923f36e5743e1d6d638f3c2402b50f0c20a5d23aa7afdec5f9237"),
    "maze512-1-0": ("mazes",
                    "4a053733e15477598968ae98fa1508d8a14d6181bcb3d79ca26c427904acc985",
                    "23893765627029168a34be9ef24784d34c7a01fb6e396f6dc3202df1cdde96df"),
    "maze512-32-0": ("mazes",
                     "b25a0b21f0366e973b603ab700e24de99570c0f8a2c61a78c44a0807057b37fc",
                     "5b79f59ef9c41b4ac7e5c3780cb2ee56a32430456a8bf29899f345238a6f39fd"),
    "maze512-8-0": ("mazes",
                    "0acd62f4e854db729240f49896b6bdc6f5127ec32d2d3f14c43f56ad99a39ecc",
                    "ee28b44b02fccbfad6f9c57e4690784c2a99c58b4e5d0b6f2c094f6c6e0e8ebb"),
    "random512-10-0": ("random",
                       "df47a4030f8967d8be60b33fecd1f6aa059132a2fe1e1b19e463dc52c0838654",
                       "96b7442d102d5dd7ede55d817f434d791dd93f2eb82196234f43d702e5ff8832"),
    "random512-25-0": ("random",
                       "a6643b4c0792784611a4bcf69bb268e4b6e2c5e467a58bfdf0f8c184189b2769",
                       "b334d92d2c6355b8336a1f3c1a617426290c5de80fa9309fc999622cf814c974"),
    "32room_000": ("rooms", "57fe06dadf5caa09c45e823521fc548398a1ebcc1c7dd89ffcee049146b88db9",
                   "adad9d786325ab627944863263a90054aa9b6f3ca1d6bae8f2902eca5015e2ff"),
    "8room_000": ("rooms", "a4bb11d357f47295a07f2f57cd40fca4853fbe87dd476b9a53e3430739e07b99",
                  "08940a4aa01cc51214f89029ee4c5fca5e6d625c8e8df64e4a449856b32d4e29"),
    "BigGameHunters": ("sc1",
                       "441ff71ca4e6361abd646f9df9f4b85c604aba6db842cfb1dd664dac8c55a4f8",
                       "9b9b34afa68eabf291a09efba75f6d61e9428361e868f89a9a04b9c90a745d2e"),
}
#: The maps of the TransPath paper's out-of-distribution test (fetched by default).
PAPER_OOD_MAPS: tuple[str, ...] = ("Berlin_1_256", "maze512-32-0", "BigGameHunters")


def default_movingai_dir() -> Path:
    """``$TRANSPATH_MOVINGAI_DIR``, else the user cache's ``movingai`` folder
    (:func:`transpath.io.cache.user_cache_dir`: ``~/.cache/transpath/movingai`` by default)."""
    env = os.environ.get("TRANSPATH_MOVINGAI_DIR")
    return Path(env).expanduser() if env else user_cache_dir("movingai")


def fetch_movingai(names: Sequence[str] | None = None, dest: Path | str | None = None,
                   from_dir: Path | str | None = None, progress: bool = True,
                   base_url: str | None = None) -> Path:
    """Get ``names`` (default: the paper's three OOD maps; ``["all"]``: every known one)
    as ``<name>.map`` and ``<name>.map.scen`` into ``dest``; returns ``dest``.

    Each file is verified against its pinned sha256 and written atomically (a temp
    name, renamed once verified); files already present with the right hash are
    skipped, so a rerun resumes. ``from_dir`` copies from a local folder holding the
    files (flat, or as ``maps/`` and ``scen/`` subfolders) instead of downloading.
    Raises :class:`TranspathError` for an unknown name, a checksum mismatch or a
    failed transfer (naming the file).
    """
    wanted = list(names) if names else list(PAPER_OOD_MAPS)
    if wanted == ["all"]:
        wanted = sorted(MOVINGAI_FILES)
    unknown = [n.removesuffix(".map") for n in wanted
               if n.removesuffix(".map") not in MOVINGAI_FILES]
    if unknown:
        raise TranspathError(f"unknown MovingAI map(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(MOVINGAI_FILES))} (or 'all')")
    out, src = fetch_folders(dest, default_movingai_dir(), from_dir)
    pattern = base_url or os.environ.get("TRANSPATH_MOVINGAI_URL") or MOVINGAI_URL
    with made_folder(out, f"--dest {out}"):  # a failed first fetch leaves no empty folder
        for name in (n.removesuffix(".map") for n in wanted):
            group, map_sha, scen_sha = MOVINGAI_FILES[name]
            for fname, sub, remote, sha in ((f"{name}.map", "maps",
                                             f"maps/{group}/{name}.map", map_sha),
                                            (f"{name}.map.scen", "scen",
                                             f"scenarios/{group}/{name}.map.scen", scen_sha)):
                target = out / fname
                if has_sha256(target, sha):
                    continue
                if src is not None:
                    cand = src / fname if (src / fname).is_file() else src / sub / fname
                    copy_verified(cand, target, sha)
                else:
                    download_verified(pattern.format(path=remote), target, sha,
                                      progress=progress)
    return out


__all__ = ["MOVINGAI_FILES", "PAPER_OOD_MAPS", "default_movingai_dir", "fetch_movingai"]
