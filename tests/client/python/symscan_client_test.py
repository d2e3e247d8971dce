#!/usr/bin/python3
"""The Python example client (client/python/symscan_client.py) against a real symscan-server:
health, resumable upload, submit, watch, structured results and the files view."""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

SERVER, GEN, SCAN, SOURCE = sys.argv[1:5]
sys.path.insert(0, os.path.join(SOURCE, "client/python"))
sys.path.insert(0, os.path.join(SOURCE, "tests/support"))
import symscan_client  # noqa: E402
import validate_json_schema  # noqa: E402

RESULT_SCHEMA = os.path.join(SOURCE, "docs/schema/result.schema.json")


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="symscan_py_")
        port_file = os.path.join(cls.tmp, "port")
        cls.log = open(os.path.join(cls.tmp, "server.log"), "w")
        cls.proc = subprocess.Popen([SERVER, "--listen", "127.0.0.1:0", "--data-dir", os.path.join(cls.tmp, "data"),
                                     "--port-file", port_file], stdout=cls.log, stderr=cls.log)
        deadline = time.time() + 60
        while not (os.path.exists(port_file) and open(port_file).read().strip()):
            if time.time() > deadline or cls.proc.poll() is not None:
                raise RuntimeError("symscan-server did not start")
            time.sleep(0.05)
        cls.client = symscan_client.Client("127.0.0.1:" + open(port_file).read().strip(), GEN)

    @classmethod
    def tearDownClass(cls):
        cls.proc.send_signal(signal.SIGTERM)
        cls.proc.wait(timeout=60)
        cls.log.close()
        shutil.rmtree(cls.tmp)

    def test_health(self):
        self.assertEqual(self.client.health(), "SERVING")
        self.assertEqual(self.client.health("symscan.v1.Symscan"), "SERVING")

    def test_upload_submit_watch_results(self):
        up = self.client.upload(SCAN)
        self.assertEqual(up.committed_size, os.path.getsize(SCAN))
        self.assertEqual(len(up.sha256), 64)
        job = self.client.submit(up.upload_id, seed=2, inner_trials=100)
        self.assertEqual(job.parameters.inner_trials, 100)
        events = []
        final = self.client.watch(job.id, events.append)
        self.assertEqual(final.state, self.client.pb.JOB_STATE_SUCCEEDED, final.error.message)
        self.assertTrue(any(e.HasField("stage") for e in events))
        r = self.client.structured_results(job.id)
        m = r["manifest"]
        self.assertGreater(m.symmetries, 0)
        self.assertEqual(len(r["labels"]["symmetry"]), m.labelled_points)
        self.assertEqual(len(r["labels"]["positions"]), 3 * m.labelled_points)
        self.assertEqual(sum(len(v) for v in r["instances"].values()), m.instances)
        for sym, pts in r["urshapes"].items():
            labelled = sum(1 for s, i in zip(r["labels"]["symmetry"], r["labels"]["instance"]) if s == sym and i == 0)
            self.assertGreater(len(pts) // 3, 0)
            self.assertGreater(labelled, 0)
        out = os.path.join(self.tmp, "files")
        manifest = self.client.fetch_files(job.id, out)
        self.assertIn("result.json", os.listdir(out))
        self.assertEqual(validate_json_schema.errors(RESULT_SCHEMA, os.path.join(out, "result.json")), [])
        self.assertEqual(sorted(os.listdir(out)), sorted(f.name for f in manifest.files))

    def test_bad_parameter_is_refused_by_name(self):
        up = self.client.upload(SCAN)
        with self.assertRaises(self.client.grpc.RpcError) as e:
            self.client.submit(up.upload_id, inner_trials=0)
        self.assertEqual(e.exception.code(), self.client.grpc.StatusCode.INVALID_ARGUMENT)
        self.assertEqual(e.exception.details(), "parameters.inner_trials must be in [1, 100000], got 0")

    def test_resumed_upload(self):
        data = open(SCAN, "rb").read()
        part = os.path.join(self.tmp, "part.ply")
        # A first stream that stops half-way (only the first chunks were sent) ...
        with open(part, "wb") as f:
            f.write(data)
        pb = self.client.pb

        def first_half():
            yield pb.UploadScanRequest(start=pb.UploadStart(upload_id="u-py-resume", file_name="part.ply",
                                                            total_size=len(data)))
            yield pb.UploadScanRequest(chunk=pb.UploadChunk(offset=0, data=data[:symscan_client.CHUNK]))

        self.client.stub.UploadScan(first_half())
        q = self.client.stub.QueryUpload(pb.QueryUploadRequest(upload_id="u-py-resume"))
        self.assertEqual(q.committed_offset, symscan_client.CHUNK)
        # ... resumes where the server committed.
        done = self.client.upload(part, upload_id="u-py-resume")
        self.assertEqual(done.committed_size, len(data))


class PythonClientTlsTest(unittest.TestCase):
    """The same client over mutual TLS with a token, certificates made with openssl now."""

    def test_mutual_tls_with_a_token(self):
        tmp = tempfile.mkdtemp(prefix="symscan_py_tls_")
        try:
            key = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
            with open(os.path.join(tmp, "server.ext"), "w") as f:
                f.write("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
            for cmd in (["openssl", "req", "-x509", *key, "-keyout", "ca.key", "-out", "ca.pem", "-days", "1",
                         "-subj", "/CN=py-test-ca"],
                        ["openssl", "req", *key, "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost"],
                        ["openssl", "x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                         "-CAcreateserial", "-out", "server.pem", "-days", "1", "-extfile", "server.ext"],
                        ["openssl", "req", *key, "-keyout", "client.key", "-out", "client.csr", "-subj", "/CN=py-client"],
                        ["openssl", "x509", "-req", "-in", "client.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                         "-CAcreateserial", "-out", "client.pem", "-days", "1"]):
                subprocess.run(cmd, cwd=tmp, check=True, capture_output=True)
            port_file = os.path.join(tmp, "port")
            j = lambda name: os.path.join(tmp, name)  # noqa: E731
            with open(j("server.log"), "w") as log:
                proc = subprocess.Popen([SERVER, "--listen", "127.0.0.1:0", "--data-dir", j("data"), "--port-file", port_file,
                                         "--workers", "0", "--token", "py-token", "--tls-cert", j("server.pem"),
                                         "--tls-key", j("server.key"), "--tls-client-ca", j("ca.pem")],
                                        stdout=log, stderr=log)
                try:
                    deadline = time.time() + 60
                    while not (os.path.exists(port_file) and open(port_file).read().strip()):
                        if time.time() > deadline or proc.poll() is not None:
                            raise RuntimeError("symscan-server did not start: " + open(j("server.log")).read())
                        time.sleep(0.05)
                    address = "127.0.0.1:" + open(port_file).read().strip()
                    c = symscan_client.Client(address, GEN, "py-token", j("ca.pem"), j("client.pem"), j("client.key"))
                    self.assertEqual(c.health(), "SERVING")
                    up = c.upload(SCAN)
                    self.assertEqual(up.committed_size, os.path.getsize(SCAN))
                    # No client certificate: the handshake fails.
                    bare = symscan_client.Client(address, GEN, "py-token", j("ca.pem"))
                    with self.assertRaises(bare.grpc.RpcError) as e:
                        bare.stub.ListJobs(bare.pb.ListJobsRequest(), metadata=bare.metadata, timeout=5)
                    self.assertIn(e.exception.code(), (bare.grpc.StatusCode.UNAVAILABLE, bare.grpc.StatusCode.DEADLINE_EXCEEDED))
                    # The certificate without the token: UNAUTHENTICATED.
                    anon = symscan_client.Client(address, GEN, None, j("ca.pem"), j("client.pem"), j("client.key"))
                    with self.assertRaises(anon.grpc.RpcError) as e:
                        anon.stub.ListJobs(anon.pb.ListJobsRequest(), timeout=5)
                    self.assertEqual(e.exception.code(), anon.grpc.StatusCode.UNAUTHENTICATED)
                finally:
                    proc.send_signal(signal.SIGTERM)
                    proc.wait(timeout=60)
        finally:
            shutil.rmtree(tmp)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
