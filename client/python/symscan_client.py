#!/usr/bin/python3
"""A small Python client for the symscan service (symscan.v1), on Debian's python3-grpcio.

The stubs are generated from proto/ at build time (build/client/python/gen; see
client/python/CMakeLists.txt) with protoc and grpc_python_plugin. Run with Debian's
interpreter, /usr/bin/python3, which sees python3-grpcio:

  /usr/bin/python3 client/python/symscan_client.py --gen build/client/python/gen \\
      --server 127.0.0.1:50051 run scan.ply --out results/

Commands: health | upload FILE | submit FILE | watch JOB | results JOB --out DIR | run FILE --out DIR
"""
import argparse
import array
import hashlib
import json
import os
import sys
import uuid

CHUNK = 1 << 20


def load_stubs(gen_dir):
    sys.path.insert(0, gen_dir)
    from symscan.v1 import symscan_pb2, symscan_pb2_grpc  # noqa: E402
    return symscan_pb2, symscan_pb2_grpc


class Client:
    """Upload, submit, watch and fetch results, as the C++ SDK does."""

    def __init__(self, server, gen_dir, token=None, tls_ca=None, tls_cert=None, tls_key=None):
        """With tls_ca (and tls_cert, tls_key for mTLS; PEM file paths) the channel is TLS."""
        import grpc
        self.grpc = grpc
        self.pb, pb_grpc = load_stubs(gen_dir)
        options = [("grpc.max_receive_message_length", 8 << 20), ("grpc.keepalive_time_ms", 30000)]
        if tls_ca or tls_cert or tls_key:
            def read(path):
                if not path:
                    return None
                with open(path, "rb") as f:
                    return f.read()
            credentials = grpc.ssl_channel_credentials(read(tls_ca), read(tls_key), read(tls_cert))
            self.channel = grpc.secure_channel(server, credentials, options=options)
        else:
            self.channel = grpc.insecure_channel(server, options=options)
        self.stub = pb_grpc.SymscanStub(self.channel)
        self.metadata = [("authorization", "Bearer " + token)] if token else []

    def health(self, service=""):
        """grpc.health.v1.Health/Check by hand (Debian has no grpc_health package)."""
        name = service.encode()
        request = (b"\x0a" + bytes([len(name)]) + name) if name else b""
        check = self.channel.unary_unary("/grpc.health.v1.Health/Check",
                                         request_serializer=lambda x: x,
                                         response_deserializer=lambda x: x)
        reply = check(request, timeout=10)
        status = reply[1] if len(reply) >= 2 and reply[0] == 0x08 else 0
        return {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}.get(status, "UNKNOWN")

    def upload(self, path, upload_id=None):
        """Uploads a file in 1 MiB chunks, resuming at the server's committed offset."""
        upload_id = upload_id or "u-" + uuid.uuid4().hex[:24]
        size = os.path.getsize(path)
        sha = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(CHUNK), b""):
                sha.update(block)
        committed = 0
        try:
            q = self.stub.QueryUpload(self.pb.QueryUploadRequest(upload_id=upload_id), metadata=self.metadata)
            committed = q.committed_offset
        except self.grpc.RpcError as e:
            if e.code() != self.grpc.StatusCode.NOT_FOUND:
                raise

        def requests():
            yield self.pb.UploadScanRequest(start=self.pb.UploadStart(
                upload_id=upload_id, file_name=os.path.basename(path), total_size=size))
            with open(path, "rb") as f:
                f.seek(committed)
                offset = committed
                for block in iter(lambda: f.read(CHUNK), b""):
                    yield self.pb.UploadScanRequest(chunk=self.pb.UploadChunk(offset=offset, data=block))
                    offset += len(block)
            yield self.pb.UploadScanRequest(finish=self.pb.UploadFinish(sha256=sha.hexdigest()))

        return self.stub.UploadScan(requests(), metadata=self.metadata)

    def submit(self, upload_id, kind="detect", idempotency_key="", **parameters):
        """Queues a job; `parameters` are Parameters fields by name (seed=2, inner_trials=50,
        mls_projection=True, ...: the CLI's flags with underscores, docs/api.md)."""
        params = self.pb.Parameters(**{k: v for k, v in parameters.items() if v is not None})
        request = self.pb.SubmitJobRequest(
            upload_id=upload_id, parameters=params, idempotency_key=idempotency_key,
            kind=self.pb.JOB_KIND_FEATURES if kind == "features" else self.pb.JOB_KIND_DETECT)
        return self.stub.SubmitJob(request, metadata=self.metadata, timeout=30)

    def watch(self, job_id, on_event=None):
        """Follows the job until it finishes; returns the final Job."""
        for event in self.stub.WatchJob(self.pb.WatchJobRequest(id=job_id), metadata=self.metadata):
            if on_event:
                on_event(event)
            if event.HasField("finished"):
                break
        return self.stub.GetJob(self.pb.GetJobRequest(id=job_id), metadata=self.metadata, timeout=30)

    def structured_results(self, job_id, start_index=0):
        """Manifest, urshape points, instances, labels and relations as Python values."""
        out = {"urshapes": {}, "instances": {}, "labels": {"symmetry": array.array("i"), "instance": array.array("i"),
                                                          "positions": array.array("f")}, "relations": []}
        request = self.pb.StreamResultsRequest(id=job_id, start_index=start_index,
                                               view=self.pb.RESULT_VIEW_STRUCTURED)
        for chunk in self.stub.StreamResults(request, metadata=self.metadata):
            part = chunk.WhichOneof("part")
            if part == "manifest":
                out["manifest"] = chunk.manifest
            elif part == "urshape_points":
                pts = out["urshapes"].setdefault(chunk.urshape_points.symmetry, array.array("f"))
                pts.frombytes(chunk.urshape_points.positions)
            elif part == "instances":
                out["instances"][chunk.instances.symmetry] = [
                    {"id": i.id, "transform": list(i.transform), "reflection": i.reflection, "points": i.points}
                    for i in chunk.instances.instances]
            elif part == "labels":
                out["labels"]["positions"].frombytes(chunk.labels.positions)
                out["labels"]["symmetry"].frombytes(chunk.labels.symmetry)
                out["labels"]["instance"].frombytes(chunk.labels.instance)
            elif part == "relations":
                out["relations"] = [{"support": r.support, "symmetry": r.symmetry} for r in chunk.relations.relations]
        if sys.byteorder != "little":
            for a in (out["labels"]["positions"], out["labels"]["symmetry"], out["labels"]["instance"]):
                a.byteswap()
        return out

    def fetch_files(self, job_id, out_dir):
        """Writes the engine's output directory (result.json, labels.ply, urshape_<id>.ply, ...)."""
        os.makedirs(out_dir, exist_ok=True)
        files = {}
        request = self.pb.StreamResultsRequest(id=job_id, view=self.pb.RESULT_VIEW_FILES)
        manifest = None
        for chunk in self.stub.StreamResults(request, metadata=self.metadata):
            if chunk.HasField("manifest"):
                manifest = chunk.manifest
            elif chunk.HasField("file"):
                f = files.get(chunk.file.name)
                if f is None:
                    f = files[chunk.file.name] = open(os.path.join(out_dir, chunk.file.name), "wb")
                f.seek(chunk.file.offset)
                f.write(chunk.file.data)
        for f in files.values():
            f.close()
        for entry in manifest.files:
            path = os.path.join(out_dir, entry.name)
            if not os.path.exists(path):
                open(path, "wb").close()
            with open(path, "rb") as f:
                if hashlib.sha256(f.read()).hexdigest() != entry.sha256:
                    raise RuntimeError(entry.name + ": sha256 mismatch")
        return manifest


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--server", default=os.environ.get("SYMSCAN_SERVER", "127.0.0.1:50051"))
    p.add_argument("--token", default=os.environ.get("SYMSCAN_TOKEN"))
    p.add_argument("--tls-ca", default=os.environ.get("SYMSCAN_TLS_CA"))
    p.add_argument("--tls-cert", default=os.environ.get("SYMSCAN_TLS_CERT"))
    p.add_argument("--tls-key", default=os.environ.get("SYMSCAN_TLS_KEY"))
    p.add_argument("--gen", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                 "../../build/client/python/gen"))
    p.add_argument("--seed", type=int)
    p.add_argument("--inner-trials", type=int)
    p.add_argument("--out")
    p.add_argument("command", choices=["health", "upload", "submit", "watch", "results", "run"])
    p.add_argument("arg", nargs="?")
    a = p.parse_args()
    c = Client(a.server, a.gen, a.token, a.tls_ca, a.tls_cert, a.tls_key)
    if a.command == "health":
        status = c.health()
        print(status)
        return 0 if status == "SERVING" else 5
    if a.command == "upload":
        print(c.upload(a.arg).upload_id)
        return 0
    if a.command in ("submit", "run"):
        job = c.submit(c.upload(a.arg).upload_id, seed=a.seed, inner_trials=a.inner_trials)
        if a.command == "submit":
            print(job.id)
            return 0
        a.arg = job.id
    if a.command in ("watch", "run"):
        job = c.watch(a.arg, lambda e: e.HasField("stage") and print(
            "%s: %d%%" % (e.stage.stage, e.stage.percent), file=sys.stderr))
        print(c.pb.JobState.Name(job.state), file=sys.stderr)
        if job.state != c.pb.JOB_STATE_SUCCEEDED:
            print(job.error.message, file=sys.stderr)
            return 1
    if a.command in ("results", "run"):
        if not a.out:
            r = c.structured_results(a.arg)
            m = r["manifest"]
            print(json.dumps({"symmetries": m.symmetries, "instances": m.instances, "labelled_points": m.labelled_points,
                              "urshape_points": {k: len(v) // 3 for k, v in r["urshapes"].items()}}, indent=2))
        else:
            m = c.fetch_files(a.arg, a.out)
            print("%d files -> %s" % (len(m.files), a.out), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
