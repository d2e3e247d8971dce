#!/usr/bin/python3
"""Offline structural checks of rendered symscan Kubernetes manifests (deploy/check.sh).

usage: validate_manifests.py --settings FILE [--node-dir DIR] RENDER.yaml...

--settings FILE  the setting names symscan-server accepts, one per line (from `symscan-server
                 --help`, or from server/config/server_config.cpp without a build).
--node-dir DIR   a directory whose node_modules hold typescript and kubernetes-types: every
                 document is then also type-checked against the Kubernetes API types
                 (kubernetes-types, generated from the Kubernetes OpenAPI spec) with tsc, which
                 reports unknown fields, missing required fields, wrong types and a kind that
                 does not belong to its apiVersion.

The checks of each RENDER (one `helm template` output) besides the types:
  documents   apiVersion/kind in the set the chart uses; metadata.name a DNS-1123 label;
              no namespace; no two documents with one kind and name
  Deployment  exactly one; selector labels on the pod template
  store       sqlite (no SYMSCAN_STORE): replicas 0 or 1, no HorizontalPodAutoscaler,
              strategy Recreate. postgresql (SYMSCAN_STORE set): SYMSCAN_STORE only from a
              secretKeyRef (never a value, never a store line in server.conf), whose Secret,
              when the render holds it, has that key with a postgresql:// URL;
              SYMSCAN_REPLICA_ID from the pod name (fieldRef metadata.name); with more than
              one replica or an autoscaler, the data volume is shared (see storage);
              RollingUpdate only on a shared data volume. A HorizontalPodAutoscaler targets
              the Deployment, which then has no replicas field, and minReplicas <=
              maxReplicas
  security    pod runAsNonRoot, non-zero runAsUser, no service account token; each
              container: allowPrivilegeEscalation false, readOnlyRootFilesystem true with a
              writable /tmp, capabilities drop ALL; resource requests (cpu, memory) and a
              memory limit
  ports       container ports named grpc and health, different; startup, readiness and
              liveness probes are gRPC probes on the health port, never the grpc port (the
              kubelet's gRPC probes speak no TLS; readiness: service symscan.v1.Symscan);
              the Service's targetPorts name or number a container port and never the
              health port; with TLS the Service port does not claim appProtocol h2c;
              Service and PodDisruptionBudget selectors match the pod labels
  config      --config points at server.conf of a mounted ConfigMap of this render; every
              server.conf line is "name = value" with a known setting (never the token);
              listen's port is the grpc port, health-listen's the health port, neither on
              loopback; data-dir is the data volume's mount path;
              terminationGracePeriodSeconds exceeds grace-seconds + 5; every flag in args is
              a known setting
  tls         tls-cert and tls-key both or neither, tls-client-ca only with them; each is a
              file that a secret volume projects (items) into a read-only mount whose mode
              gives others nothing; every secret volume is mounted read-only; insecure is
              true or false, and true only without TLS; with SYMSCAN_TOKEN set the config
              has TLS or insecure = true (symscan-server refuses to start otherwise)
  env         SYMSCAN_* variables are known settings (or SYMSCAN_SERVER, the CLI's, which
              is 127.0.0.1:<health port> for `symscan health` in the pod);
              SYMSCAN_TOKEN only from a secretKeyRef, whose Secret, when the render holds
              it, has that key
  storage     the data volume is this render's PersistentVolumeClaim (with a storage
              request; sqlite: ReadWriteOnce or ReadWriteOncePod, never ReadWriteMany),
              an existing claim, or an emptyDir; several postgresql replicas: a
              ReadWriteMany claim of the render or an existing claim, never an emptyDir
"""
import argparse
import base64
import json
import os
import re
import subprocess
import sys
import tempfile

import yaml

# (apiVersion, kind) -> kubernetes-types module and type name.
TYPES = {
    ("v1", "ConfigMap"): ("core/v1", "ConfigMap"),
    ("v1", "Secret"): ("core/v1", "Secret"),
    ("v1", "Service"): ("core/v1", "Service"),
    ("v1", "PersistentVolumeClaim"): ("core/v1", "PersistentVolumeClaim"),
    ("apps/v1", "Deployment"): ("apps/v1", "Deployment"),
    ("policy/v1", "PodDisruptionBudget"): ("policy/v1", "PodDisruptionBudget"),
    ("autoscaling/v2", "HorizontalPodAutoscaler"): ("autoscaling/v2", "HorizontalPodAutoscaler"),
}
DNS_LABEL = re.compile(r"^[a-z0-9]([-a-z0-9]{0,61}[a-z0-9])?$")
CONFIG_PATH = "/etc/symscan/server.conf"


class Checker:
    def __init__(self, render, settings):
        self.render = render
        self.settings = settings
        self.errors = []
        self.checked = 0

    def check(self, ok, what):
        self.checked += 1
        if not ok:
            self.errors.append(f"{self.render}: {what}")
        return ok

    def run(self, docs):
        c = self.check
        by_kind = {}
        seen = set()
        for d in docs:
            key = (d.get("apiVersion"), d.get("kind"))
            name = (d.get("metadata") or {}).get("name", "")
            c(key in TYPES, f"{key[1]}/{name}: apiVersion/kind {key} is not one the chart renders")
            c(isinstance(name, str) and DNS_LABEL.match(name) is not None, f"{key[1]}: metadata.name {name!r} is not a DNS-1123 label")
            c("namespace" not in (d.get("metadata") or {}), f"{key[1]}/{name}: metadata.namespace is set (helm/kubectl choose it)")
            c((key[1], name) not in seen, f"{key[1]}/{name} appears twice")
            seen.add((key[1], name))
            by_kind.setdefault(key[1], []).append(d)

        deps = by_kind.get("Deployment", [])
        if not c(len(deps) == 1, f"{len(deps)} Deployments, expected 1"):
            return
        dep = deps[0]
        spec = dep.get("spec") or {}
        tmpl = spec.get("template") or {}
        pod_labels = (tmpl.get("metadata") or {}).get("labels") or {}
        match = (spec.get("selector") or {}).get("matchLabels") or {}
        c(match and all(pod_labels.get(k) == v for k, v in match.items()), "Deployment selector.matchLabels not on the pod template")

        pod = tmpl.get("spec") or {}
        psc = pod.get("securityContext") or {}
        c(psc.get("runAsNonRoot") is True, "pod securityContext.runAsNonRoot is not true")
        c(isinstance(psc.get("runAsUser"), int) and psc.get("runAsUser") > 0, "pod securityContext.runAsUser is not a non-zero uid")
        c(pod.get("automountServiceAccountToken") is False, "pod mounts a service account token (automountServiceAccountToken not false)")
        volumes = {v.get("name"): v for v in pod.get("volumes") or []}
        containers = pod.get("containers") or []
        if not c(len(containers) == 1, f"{len(containers)} containers, expected 1"):
            return
        ctr = containers[0]
        csc = ctr.get("securityContext") or {}
        c(csc.get("allowPrivilegeEscalation") is False, "container allowPrivilegeEscalation is not false")
        c(csc.get("readOnlyRootFilesystem") is True, "container readOnlyRootFilesystem is not true")
        c("ALL" in ((csc.get("capabilities") or {}).get("drop") or []), "container capabilities do not drop ALL")
        res = ctr.get("resources") or {}
        c(all(k in (res.get("requests") or {}) for k in ("cpu", "memory")), "container has no cpu and memory requests")
        c("memory" in (res.get("limits") or {}), "container has no memory limit")
        mounts = {m.get("mountPath"): m for m in ctr.get("volumeMounts") or []}
        for m in mounts.values():
            c(m.get("name") in volumes, f"volumeMount {m.get('mountPath')} names no volume ({m.get('name')})")
        if csc.get("readOnlyRootFilesystem"):
            tmp = mounts.get("/tmp")
            c(tmp is not None and "emptyDir" in volumes.get(tmp.get("name"), {}), "read-only root file system without an emptyDir on /tmp")

        grpc_ports = [p for p in ctr.get("ports") or [] if p.get("name") == "grpc"]
        health_ports = [p for p in ctr.get("ports") or [] if p.get("name") == "health"]
        if not c(len(grpc_ports) == 1, "no container port named grpc"):
            return
        if not c(len(health_ports) == 1, "no container port named health (the plaintext health-listen port of the probes)"):
            return
        port = grpc_ports[0].get("containerPort")
        health_port = health_ports[0].get("containerPort")
        c(health_port != port, f"the health and grpc container ports are both {port}")
        for probe, service in (("startupProbe", ""), ("readinessProbe", "symscan.v1.Symscan"), ("livenessProbe", "")):
            p = ctr.get(probe)
            if c(isinstance(p, dict) and isinstance(p.get("grpc"), dict), f"{probe} is missing or not a gRPC probe"):
                c(p["grpc"].get("port") == health_port,
                  f"{probe} grpc.port {p['grpc'].get('port')} is not the plaintext health port {health_port}")
                c(p["grpc"].get("service", "") == service, f"{probe} grpc.service {p['grpc'].get('service', '')!r}, expected {service!r}")
        ports_by_name = {p.get("name"): p.get("containerPort") for p in ctr.get("ports") or []}
        service_ports = []
        for svc in by_kind.get("Service", []):
            sel = (svc.get("spec") or {}).get("selector") or {}
            c(sel and all(pod_labels.get(k) == v for k, v in sel.items()), f"Service {svc['metadata']['name']} selector does not match the pod labels")
            for sp in (svc.get("spec") or {}).get("ports") or []:
                t = sp.get("targetPort", sp.get("port"))
                c(t in ports_by_name or t in ports_by_name.values(), f"Service port {sp.get('name')} targetPort {t!r} is no container port")
                c(t not in ("health", health_port), f"Service port {sp.get('name')} exposes the plaintext health port")
                service_ports.append(sp)
        for pdb in by_kind.get("PodDisruptionBudget", []):
            ps = pdb.get("spec") or {}
            sel = (ps.get("selector") or {}).get("matchLabels") or {}
            c(sel and all(pod_labels.get(k) == v for k, v in sel.items()), "PodDisruptionBudget selector does not match the pod labels")
            c(("minAvailable" in ps) != ("maxUnavailable" in ps), "PodDisruptionBudget needs exactly one of minAvailable, maxUnavailable")

        # server.conf from the mounted ConfigMap, and the flags.
        args = ctr.get("args") or []
        for a in args:
            if a.startswith("--"):
                c(a[2:].split("=")[0] in self.settings, f"container arg {a} is not a symscan-server flag")
        c(args[:2] == ["--config", CONFIG_PATH], f"container args {args} do not start with --config {CONFIG_PATH}")
        conf_mount = mounts.get(os.path.dirname(CONFIG_PATH))
        cm_name = ((volumes.get(conf_mount.get("name")) or {}).get("configMap") or {}).get("name") if conf_mount else None
        cms = [d for d in by_kind.get("ConfigMap", []) if d["metadata"]["name"] == cm_name]
        conf = {}
        if c(len(cms) == 1 and "server.conf" in (cms[0].get("data") or {}),
             f"no ConfigMap of this render with server.conf is mounted at {os.path.dirname(CONFIG_PATH)}"):
            for n, line in enumerate(cms[0]["data"]["server.conf"].splitlines(), 1):
                line = line.split("#", 1)[0].strip()
                if not line:
                    continue
                if not c("=" in line, f"server.conf:{n}: not 'name = value': {line!r}"):
                    continue
                name, value = (s.strip() for s in line.split("=", 1))
                name = name.replace("_", "-")
                c(name in self.settings and name != "config", f"server.conf:{n}: unknown setting {name!r}")
                c(name != "token", "server.conf holds the token (it belongs in a Secret)")
                conf[name] = value
        listen = conf.get("listen", "127.0.0.1:50051")
        c(listen.rsplit(":", 1)[-1] == str(port), f"server.conf listen={listen} is not on the grpc port {port}")
        c(not listen.startswith("127."), f"server.conf listen={listen} is loopback only: probes and the Service cannot reach it")
        hl = conf.get("health-listen", "")
        c(hl.rsplit(":", 1)[-1] == str(health_port), f"server.conf health-listen={hl!r} is not on the health port {health_port}")
        c(not hl.startswith("127.") and not hl.startswith("localhost"), f"server.conf health-listen={hl} is loopback only: the kubelet's probes cannot reach it")
        data_dir = conf.get("data-dir", "symscan-data")
        dm = mounts.get(data_dir)
        c(dm is not None and dm.get("name") == "data", f"data-dir {data_dir} is not the mount path of the data volume")
        grace = float(conf.get("grace-seconds", "30"))
        tgps = pod.get("terminationGracePeriodSeconds", 30)
        c(tgps > grace + 5, f"terminationGracePeriodSeconds={tgps} does not exceed grace-seconds={grace} + 5")

        # TLS: PEM files from read-only secret mounts; the token needs TLS or insecure = true.
        for m in mounts.values():
            if "secret" in (volumes.get(m.get("name")) or {}):
                c(m.get("readOnly") is True, f"secret volume {m.get('name')} is mounted at {m.get('mountPath')} without readOnly: true")
        tls = {k: conf[k] for k in ("tls-cert", "tls-key", "tls-client-ca") if conf.get(k)}
        c(("tls-cert" in tls) == ("tls-key" in tls), f"server.conf has {sorted(tls)}: tls-cert and tls-key go together")
        c("tls-client-ca" not in tls or "tls-cert" in tls, "server.conf tls-client-ca (mTLS) without tls-cert")
        for k, path in tls.items():
            m = mounts.get(os.path.dirname(path))
            vol = volumes.get(m.get("name")) if m else None
            sec = (vol or {}).get("secret")
            if not c(isinstance(sec, dict), f"server.conf {k}={path}: {os.path.dirname(path)} is not the mount of a secret volume"):
                continue
            items = {i.get("path"): i.get("key") for i in sec.get("items") or []}
            c(os.path.basename(path) in items,
              f"{k}={path}: the secret volume {m.get('name')} (Secret {sec.get('secretName')}) projects no item to {os.path.basename(path)}")
            mode = sec.get("defaultMode", 0o644)
            c(isinstance(mode, int) and mode & 0o007 == 0, f"{k}: secret volume {m.get('name')} defaultMode {oct(mode) if isinstance(mode, int) else mode!r} is readable by others")
        insecure = conf.get("insecure", "false")
        c(insecure in ("true", "false"), f"server.conf insecure={insecure!r} is not true or false")
        c(not (insecure == "true" and tls), "server.conf sets insecure = true and TLS: insecure is for a port without TLS")
        env_names = {e.get("name") for e in ctr.get("env") or []}
        env = {e.get("name"): e for e in ctr.get("env") or []}
        if "SYMSCAN_TOKEN" in env_names:
            c("tls-cert" in tls or insecure == "true",
              "SYMSCAN_TOKEN is set but server.conf has neither tls-cert nor insecure = true: symscan-server refuses to start")
        for sp in service_ports:
            if "tls-cert" in tls:
                c(sp.get("appProtocol") != "kubernetes.io/h2c", f"Service port {sp.get('name')} says appProtocol kubernetes.io/h2c but serves TLS")

        secrets = {d["metadata"]["name"]: d for d in by_kind.get("Secret", [])}
        for e in ctr.get("env") or []:
            name = e.get("name", "")
            if name.startswith("SYMSCAN_") and name != "SYMSCAN_SERVER":
                c(name[8:].lower().replace("_", "-") in self.settings, f"env {name} is not a symscan-server setting")
            if name == "SYMSCAN_SERVER":
                c(e.get("value") == f"127.0.0.1:{health_port}", f"env SYMSCAN_SERVER={e.get('value')!r}, expected 127.0.0.1:{health_port} (symscan health in the pod)")
            if name == "SYMSCAN_TOKEN":
                ref = (e.get("valueFrom") or {}).get("secretKeyRef")
                if c("value" not in e and isinstance(ref, dict), "SYMSCAN_TOKEN is not taken from a secretKeyRef"):
                    s = secrets.get(ref.get("name"))
                    if s is not None:
                        data = s.get("data") or {}
                        c(ref.get("key") in data or ref.get("key") in (s.get("stringData") or {}),
                          f"Secret {ref.get('name')} has no key {ref.get('key')}")
                        for k, v in data.items():
                            try:
                                base64.b64decode(v, validate=True)
                            except Exception:
                                c(False, f"Secret {ref.get('name')} data.{k} is not base64")

        # The job store, and the replicas it allows.
        postgresql = "SYMSCAN_STORE" in env
        store_line = conf.get("store", "")
        c(not store_line or store_line.startswith("sqlite:"),
          "server.conf has a store line other than sqlite:PATH (a PostgreSQL URL holds a password: it belongs in a Secret)")
        hpas = by_kind.get("HorizontalPodAutoscaler", [])
        strategy = (spec.get("strategy") or {}).get("type")
        replicas = spec.get("replicas")
        for hpa in hpas:
            hs = hpa.get("spec") or {}
            ref = hs.get("scaleTargetRef") or {}
            c(ref.get("kind") == "Deployment" and ref.get("name") == dep["metadata"]["name"],
              f"HorizontalPodAutoscaler {hpa['metadata']['name']} does not target Deployment {dep['metadata']['name']}")
            c(isinstance(hs.get("maxReplicas"), int) and hs.get("minReplicas", 1) <= hs["maxReplicas"],
              f"HorizontalPodAutoscaler minReplicas {hs.get('minReplicas')} > maxReplicas {hs.get('maxReplicas')}")
            c("replicas" not in spec, "the Deployment sets replicas although a HorizontalPodAutoscaler scales it (each upgrade would reset them)")
        multi = bool(hpas) or (isinstance(replicas, int) and replicas > 1)
        if postgresql:
            e = env["SYMSCAN_STORE"]
            ref = (e.get("valueFrom") or {}).get("secretKeyRef")
            if c("value" not in e and isinstance(ref, dict), "SYMSCAN_STORE (a URL with a password) is not taken from a secretKeyRef"):
                s = secrets.get(ref.get("name"))
                if s is not None and c(ref.get("key") in (s.get("data") or {}), f"Secret {ref.get('name')} has no key {ref.get('key')}"):
                    try:
                        url = base64.b64decode(s["data"][ref["key"]], validate=True).decode()
                    except Exception:
                        url = ""
                    c(url.startswith(("postgresql://", "postgres://")), f"Secret {ref.get('name')} key {ref.get('key')} is not a postgresql:// URL")
            rid = env.get("SYMSCAN_REPLICA_ID") or {}
            c(((rid.get("valueFrom") or {}).get("fieldRef") or {}).get("fieldPath") == "metadata.name",
              "SYMSCAN_REPLICA_ID is not the pod name (valueFrom.fieldRef.fieldPath metadata.name): replicas need unique lease owner names")
            c(strategy in ("Recreate", "RollingUpdate"), f"Deployment strategy {strategy!r}")
        else:
            c(replicas in (0, 1), f"Deployment replicas={replicas}: the sqlite store allows 0 or 1")
            c(not hpas, "a HorizontalPodAutoscaler is rendered: the sqlite store allows one replica")
            c(strategy == "Recreate", "Deployment strategy is not Recreate (two pods would share jobs.db)")

        data = volumes.get("data")
        if c(data is not None, "no volume named data"):
            claim = (data.get("persistentVolumeClaim") or {}).get("claimName")
            pvcs = {d["metadata"]["name"]: d for d in by_kind.get("PersistentVolumeClaim", [])}
            shared = False
            if claim in pvcs:
                ps = pvcs[claim].get("spec") or {}
                modes = ps.get("accessModes") or []
                shared = "ReadWriteMany" in modes
                if postgresql:
                    c(modes and set(modes) <= {"ReadWriteOnce", "ReadWriteOncePod", "ReadWriteMany"},
                      f"PersistentVolumeClaim {claim} accessModes {modes}")
                else:
                    c(modes in (["ReadWriteOnce"], ["ReadWriteOncePod"]),
                      f"PersistentVolumeClaim {claim} accessModes {modes}: one node, one server (the sqlite store; no jobs.db on NFS)")
                c("storage" in ((ps.get("resources") or {}).get("requests") or {}), f"PersistentVolumeClaim {claim} requests no storage")
            elif claim is not None:
                shared = multi  # an existing claim: the chart takes it to be ReadWriteMany when several pods mount it
            else:
                c("emptyDir" in data, "the data volume is neither a PersistentVolumeClaim nor an emptyDir")
            for d in pvcs:
                c(d == claim, f"PersistentVolumeClaim {d} is not the data volume")
            if postgresql and multi:
                c(shared, "several replicas (or an autoscaler) without a shared data volume: they need one ReadWriteMany claim (or an existing claim), never an emptyDir or a ReadWriteOnce claim")
            if strategy == "RollingUpdate":
                c(shared, "RollingUpdate on a data volume that one node mounts: the new pod would wait for the old pod's volume")

def type_check(node_dir, docs_by_render):
    """tsc against kubernetes-types; returns (errors, documents checked)."""
    lines = []
    spans = []
    imports = {}
    body = []
    for render, docs in docs_by_render:
        for d in docs:
            key = (d.get("apiVersion"), d.get("kind"))
            if key not in TYPES:
                continue
            mod, typ = TYPES[key]
            alias = f"{typ}_{mod.replace('/', '_')}"
            imports[alias] = (mod, typ)
            text = json.dumps(d, indent=2).splitlines()
            spans.append((len(body), len(body) + len(text) + 1, f"{render}: {d['kind']}/{d['metadata'].get('name')}"))
            body.append(f"export const doc{len(spans)}: {alias} = {text[0]}")
            body.extend(text[1:])
            body[-1] += ";"
    head = [f'import type {{ {typ} as {alias} }} from "kubernetes-types/{mod}";' for alias, (mod, typ) in sorted(imports.items())]
    lines = head + body
    offset = len(head)
    with tempfile.TemporaryDirectory(dir=node_dir, prefix="tscheck.") as tmp:
        src = os.path.join(tmp, "manifests.ts")
        with open(src, "w") as f:
            f.write("\n".join(lines) + "\n")
        tsc = os.path.join(node_dir, "node_modules", "typescript", "bin", "tsc")
        r = subprocess.run(["node", tsc, "--noEmit", "--strict", "--skipLibCheck", "--pretty", "false",
                            "--moduleResolution", "node", "--target", "es2020", src],
                           capture_output=True, text=True, cwd=tmp)
    errors = []
    for out in r.stdout.splitlines():
        m = re.match(r".*manifests\.ts\((\d+),(\d+)\): (.*)", out)
        if not m:
            if out.strip():
                errors.append(out)
            continue
        ln = int(m.group(1)) - 1 - offset
        where = next((label for a, b, label in spans if a <= ln < b), "?")
        errors.append(f"{where}: `{lines[int(m.group(1)) - 1].strip()}`: {m.group(3)}")
    if r.returncode != 0 and not errors:
        errors.append(f"tsc failed: {r.stderr.strip() or r.stdout.strip()}")
    return errors, len(spans)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--settings", required=True)
    ap.add_argument("--node-dir")
    ap.add_argument("renders", nargs="+")
    a = ap.parse_args()
    with open(a.settings) as f:
        settings = {l.strip() for l in f if l.strip()}
    errors = []
    docs_by_render = []
    checked = 0
    for path in a.renders:
        with open(path) as f:
            docs = [d for d in yaml.safe_load_all(f) if d]
        ck = Checker(os.path.basename(path), settings)
        ck.run(docs)
        errors += ck.errors
        checked += ck.checked
        docs_by_render.append((os.path.basename(path), docs))
        print(f"  {os.path.basename(path)}: {len(docs)} documents ({', '.join(sorted({d['kind'] for d in docs}))}), {ck.checked} checks")
    if a.node_dir:
        terrs, n = type_check(a.node_dir, docs_by_render)
        errors += terrs
        print(f"  tsc: {n} documents type-checked against kubernetes-types")
    for e in errors:
        print(f"FAIL {e}", file=sys.stderr)
    print(f"  {checked} structural checks, {len(errors)} failures")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
