"""Cached judgements of a policy (a results JSON per policy and condition set), tied to the file of the policy
they judged: its sha1 is stored in the JSON, and a judgement of another version of the file is made again, not
reused (the RL page's CMA-ES row once kept the runs of a policy searched again since)."""
import hashlib
import json
from pathlib import Path

from lacectl.controllers.demonstration import ALIASES
from lacectl.files import shipped


def policy_file(policy, backend: str = "") -> Path:
    """The file a policy comes from: a path as it is, a shipped demonstration's name (or alias) its YAML."""
    if Path(str(policy)).is_file():
        return Path(str(policy))
    return shipped("demonstrations", f"{backend}-{policy}" if policy in ALIASES else str(policy))


def file_sha1(path) -> str:
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:12]


def still_valid(path: Path, source) -> bool:
    """Whether `path` holds a judgement of `source` as it is now; one of another version is removed (and said)."""
    if not path.exists():
        return False
    if json.loads(path.read_text()).get("policy_sha1") == file_sha1(source):
        return True
    print(f"  {path.name}: judged for another version of {source}: judged again", flush=True)
    path.unlink()
    return False


def stamp(path: Path, source) -> None:
    """Store the sha1 of the policy file a judgement judged in its JSON."""
    data = json.loads(path.read_text())
    data["policy_sha1"] = file_sha1(source)
    path.write_text(json.dumps(data, indent=1))
