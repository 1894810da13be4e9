"""A stand-in for the Hugging Face Hub on 127.0.0.1, for the duration of one test.

It serves, from memory, the HTTP API huggingface_hub 1.x speaks to create a repo, upload a folder (README metadata
check, preupload, LFS batch + basic PUT + verify, NDJSON commit, tree listing for deletions) and download files
(resolve):

    with LocalHub(token="hf_test", lfs=True) as hub:    # HF_ENDPOINT=hub.url in the client's environment
        ...
        hub.repos["user/name"].files                      # {path: bytes} as committed

`lfs=True` answers preupload like the Hub does for `*.safetensors` / `*.png` (LFS, uploaded with the basic transfer;
the client must run with HF_HUB_DISABLE_XET=1, as without hf_xet, since this server does not speak Xet's CAS
protocol); `lfs=False` answers "regular" for every file, which the default hf_xet pipeline commits inline. Requests
this server does not implement are answered 404 and listed in `hub.unhandled`, so a test sees every call it missed.
"""

from __future__ import annotations

import base64
import hashlib
import json
import re
import threading
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import parse_qs, unquote, urlsplit

import yaml

LFS_SUFFIXES = (".safetensors", ".png")
GITATTRIBUTES = b"*.safetensors filter=lfs diff=lfs merge=lfs -text\n*.png filter=lfs diff=lfs merge=lfs -text\n"
REPO = r"(?P<repo>[\w.-]+/[\w.-]+)"


def git_blob_sha1(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


@dataclass
class Repo:
    private: bool
    files: dict[str, bytes] = field(default_factory=lambda: {".gitattributes": GITATTRIBUTES})
    lfs_paths: set[str] = field(default_factory=set)
    commits: list[str] = field(default_factory=lambda: [hashlib.sha1(b"initial").hexdigest()])
    commit_messages: list[str] = field(default_factory=list)


class HubRequestError(Exception):
    def __init__(self, status: int, message: str, error_code: str | None = None):
        super().__init__(message)
        self.status, self.error_code = status, error_code


class LocalHub:
    def __init__(self, token: str, lfs: bool = True):
        self.token, self.lfs = token, lfs
        self.repos: dict[str, Repo] = {}
        self.lfs_objects: dict[str, bytes] = {}  # sha256 -> content, from basic-transfer PUTs
        self.requests: list[str] = []  # "METHOD /path" in arrival order
        self.unhandled: list[str] = []
        self.validated_metadata: list[dict] = []  # README.md metadata blocks checked by /api/validate-yaml
        self._lock = threading.Lock()
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), _handler_for(self))
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, name="local-hub", daemon=True)
        self._routes = [
            ("POST", re.compile(r"/api/repos/create"), self._create_repo),
            ("POST", re.compile(r"/api/validate-yaml"), self._validate_yaml),
            ("POST", re.compile(rf"/api/models/{REPO}/preupload/(?P<rev>[^/]+)"), self._preupload),
            ("POST", re.compile(rf"/api/models/{REPO}/commit/(?P<rev>[^/]+)"), self._commit),
            ("GET", re.compile(rf"/api/models/{REPO}/tree/(?P<rev>[^/]+)(?P<path>/.*)?"), self._tree),
            ("POST", re.compile(rf"/{REPO}\.git/info/lfs/objects/batch"), self._lfs_batch),
            ("PUT", re.compile(r"/lfs-objects/(?P<oid>[0-9a-f]{64})"), self._lfs_put),
            ("POST", re.compile(r"/lfs-verify/(?P<oid>[0-9a-f]{64})"), self._lfs_verify),
            ("HEAD", re.compile(rf"/{REPO}/resolve/(?P<rev>[^/]+)/(?P<path>.+)"), self._resolve),
            ("GET", re.compile(rf"/{REPO}/resolve/(?P<rev>[^/]+)/(?P<path>.+)"), self._resolve),
        ]

    @property
    def url(self) -> str:
        host, port = self._server.server_address[:2]
        return f"http://{host}:{port}"

    def __enter__(self) -> LocalHub:
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=10)

    def add_repo(self, repo_id: str, files: dict[str, bytes], private: bool = False) -> None:
        """A repo that already exists, e.g. with files from an earlier push."""
        repo = Repo(private=private)
        repo.files.update(files)
        self.repos[repo_id] = repo

    # ---- dispatch --------------------------------------------------------------------------------------------------

    def handle(self, method: str, target: str, headers: Any, body: bytes) -> tuple[int, dict[str, str], bytes]:
        parts = urlsplit(target)
        path, query = unquote(parts.path), parse_qs(parts.query)
        with self._lock:
            self.requests.append(f"{method} {parts.path}")
            for route_method, pattern, fn in self._routes:
                match = pattern.fullmatch(path)
                if route_method == method and match:
                    try:
                        return fn(match.groupdict(), query, headers, body, head=method == "HEAD")
                    except HubRequestError as exc:
                        extra = {"X-Error-Code": exc.error_code} if exc.error_code else {}
                        return _json(exc.status, {"error": str(exc)}, extra)
            self.unhandled.append(f"{method} {target}")
            return _json(404, {"error": f"the local hub does not implement {method} {parts.path}"})

    def _authorize(self, headers: Any) -> None:
        if headers.get("authorization") != f"Bearer {self.token}":
            raise HubRequestError(401, "Invalid credentials in Authorization header")

    def _repo(self, repo_id: str, rev: str | None = None) -> Repo:
        if repo_id not in self.repos:
            raise HubRequestError(404, f"Repository {repo_id} not found", "RepoNotFound")
        if rev is not None and unquote(rev) != "main":
            raise HubRequestError(404, f"Invalid rev id: {rev}", "RevisionNotFound")
        return self.repos[repo_id]

    # ---- API -------------------------------------------------------------------------------------------------------

    def _create_repo(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        self._authorize(headers)
        payload = json.loads(body)
        repo_id = f"{payload['organization']}/{payload['name']}" if payload.get("organization") else payload["name"]
        if payload.get("type", "model") != "model":
            raise HubRequestError(400, "the local hub only hosts model repos")
        if repo_id in self.repos:  # the Hub's 409 names the repo's URL, which create_repo(exist_ok=True) returns
            return _json(409, {"error": "You already created this model repo", "url": f"{self.url}/{repo_id}"})
        self.repos[repo_id] = Repo(private=payload.get("visibility") == "private")
        return _json(200, {"url": f"{self.url}/{repo_id}", "name": repo_id})

    def _validate_yaml(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        """README.md metadata must be a YAML mapping between `---` lines (the Hub checks much more)."""
        content = json.loads(body)["content"]
        match = re.match(r"---\n(.*?)\n---\n", content, re.DOTALL)
        try:
            metadata = yaml.safe_load(match.group(1)) if match else None
        except yaml.YAMLError as exc:
            return _json(400, {"errors": [{"message": f"invalid YAML: {exc}"}], "warnings": []})
        if not isinstance(metadata, dict):
            return _json(400, {"errors": [{"message": "no YAML metadata block"}], "warnings": []})
        self.validated_metadata.append(metadata)
        return _json(200, {"errors": [], "warnings": []})

    def _preupload(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        self._authorize(headers)
        self._repo(m["repo"], m["rev"])
        files = []
        for f in json.loads(body)["files"]:
            lfs = self.lfs and (f["path"].endswith(LFS_SUFFIXES) or f["size"] > 10 * 2**20)
            files.append({"path": f["path"], "uploadMode": "lfs" if lfs else "regular", "shouldIgnore": False})
        return _json(200, {"files": files, "commitOid": self.repos[m["repo"]].commits[-1]})

    def _lfs_batch(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        self._authorize(headers)
        self._repo(m["repo"])
        request = json.loads(body)
        if request.get("operation") != "upload" or "basic" not in request.get("transfers", []):
            raise HubRequestError(400, "the local hub offers only the basic upload transfer")
        objects = []
        for obj in request["objects"]:
            entry = {"oid": obj["oid"], "size": obj["size"], "authenticated": True}
            if obj["oid"] not in self.lfs_objects:
                entry["actions"] = {
                    "upload": {"href": f"{self.url}/lfs-objects/{obj['oid']}"},
                    "verify": {"href": f"{self.url}/lfs-verify/{obj['oid']}"},
                }
            objects.append(entry)
        return _json(200, {"transfer": "basic", "objects": objects, "hash_algo": "sha256"})

    def _lfs_put(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        if hashlib.sha256(body).hexdigest() != m["oid"]:
            raise HubRequestError(400, "uploaded content does not match its sha256 oid")
        self.lfs_objects[m["oid"]] = body
        return 200, {"Content-Length": "0"}, b""

    def _lfs_verify(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        obj = json.loads(body)
        if obj["oid"] != m["oid"] or len(self.lfs_objects.get(m["oid"], b"")) != obj["size"]:
            raise HubRequestError(404, f"LFS object {m['oid']} was not uploaded")
        return _json(200, {})

    def _commit(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        self._authorize(headers)
        repo = self._repo(m["repo"], m["rev"])
        lines = [json.loads(line) for line in body.splitlines() if line.strip()]
        if not lines or lines[0]["key"] != "header":
            raise HubRequestError(400, "a commit starts with its header line")
        files, lfs_paths = dict(repo.files), set(repo.lfs_paths)
        for line in lines[1:]:
            key, value = line["key"], line["value"]
            path = value["path"]
            if key == "file":
                files[path] = base64.b64decode(value["content"])
                lfs_paths.discard(path)
            elif key == "lfsFile":
                if value["oid"] not in self.lfs_objects:
                    raise HubRequestError(400, f"LFS object {value['oid']} for {path} was never uploaded")
                files[path] = self.lfs_objects[value["oid"]]
                lfs_paths.add(path)
            elif key == "deletedFile":
                files.pop(path, None)
            elif key == "deletedFolder":
                files = {p: c for p, c in files.items() if not p.startswith(path.rstrip("/") + "/")}
            else:
                raise HubRequestError(400, f"unknown commit operation {key!r}")
        repo.files, repo.lfs_paths = files, lfs_paths & set(files)
        repo.commits.append(hashlib.sha1(f"{m['repo']}:{len(repo.commits)}".encode()).hexdigest())
        repo.commit_messages.append(lines[0]["value"]["summary"])
        oid = repo.commits[-1]
        return _json(200, {"commitUrl": f"{self.url}/{m['repo']}/commit/{oid}", "commitOid": oid, "success": True})

    def _tree(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        self._authorize(headers)
        repo = self._repo(m["repo"], m["rev"])
        prefix = (m.get("path") or "").strip("/")
        entries = []
        for path, content in sorted(repo.files.items()):
            if prefix and not path.startswith(prefix + "/"):
                continue
            entry = {"type": "file", "path": path, "size": len(content), "oid": git_blob_sha1(content)}
            if path in repo.lfs_paths:
                entry["lfs"] = {"oid": hashlib.sha256(content).hexdigest(), "size": len(content), "pointerSize": 134}
            entries.append(entry)
        return _json(200, entries)

    def _resolve(self, m: dict, q: dict, headers: Any, body: bytes, head: bool) -> tuple:
        repo = self._repo(m["repo"], m["rev"])
        if repo.private:
            self._authorize(headers)
        if m["path"] not in repo.files:
            raise HubRequestError(404, f"{m['path']} does not exist in {m['repo']}", "EntryNotFound")
        content = repo.files[m["path"]]
        etag = hashlib.sha256(content).hexdigest() if m["path"] in repo.lfs_paths else git_blob_sha1(content)
        out = {"X-Repo-Commit": repo.commits[-1], "ETag": f'"{etag}"', "Content-Length": str(len(content))}
        return 200, out, b"" if head else content


def _json(status: int, data: Any, headers: dict[str, str] | None = None) -> tuple[int, dict[str, str], bytes]:
    body = json.dumps(data).encode()
    return status, {"Content-Type": "application/json", "Content-Length": str(len(body)), **(headers or {})}, body


def _handler_for(hub: LocalHub) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def _body(self) -> bytes:
            if self.headers.get("Transfer-Encoding", "").lower() == "chunked":
                chunks = []
                while size := int(self.rfile.readline().split(b";")[0].strip(), 16):
                    chunks.append(self.rfile.read(size))
                    self.rfile.readline()
                while self.rfile.readline().strip():  # trailers, up to the blank line
                    pass
                return b"".join(chunks)
            return self.rfile.read(int(self.headers.get("Content-Length") or 0))

        def _serve(self) -> None:
            body = b"" if self.command in ("GET", "HEAD") else self._body()
            status, headers, payload = hub.handle(self.command, self.path, self.headers, body)
            self.send_response(status)
            for key, value in headers.items():
                self.send_header(key, value)
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(payload)

        do_GET = do_HEAD = do_POST = do_PUT = _serve

        def log_message(self, format: str, *args: Any) -> None:  # keep pytest output clean
            pass

    return Handler
