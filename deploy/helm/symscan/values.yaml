# Values of the symscan chart. values.schema.json validates them.

image:
  # The image built from deploy/container/Containerfile, pushed to a registry the cluster reads.
  repository: symscan-server
  # Defaults to the chart's appVersion.
  tag: ""
  pullPolicy: IfNotPresent
imagePullSecrets: []

nameOverride: ""
fullnameOverride: ""

# The job store.
store:
  # sqlite: jobs.db in the data directory, opened by one process, so replicaCount must be 0
  # or 1 and autoscaling stays off (the templates fail otherwise).
  # postgresql: a PostgreSQL 15+ database shared by any number of replicas, which then all
  # mount one data volume (persistence.accessModes ReadWriteMany, or persistence.existingClaim).
  type: sqlite
  # postgresql: a Secret you create whose key secretKey holds the store URL
  # postgresql://USER:PASSWORD@HOST:PORT/DB, given to the server as SYMSCAN_STORE, e.g.
  #   kubectl create secret generic symscan-store --from-literal=url='postgresql://symscan:PASSWORD@db:5432/symscan'
  # The pod does not start until it exists.
  existingSecret: ""
  secretKey: url
  # For tests only: the URL itself, when existingSecret is empty. The chart then creates a
  # Secret <fullname>-store with it, and the password is stored in the release as well
  # (helm get values shows it).
  url: ""

# 0 stops the server (the PersistentVolumeClaim and its data stay). More than 1 needs
# store.type=postgresql and a shared data volume; it fails with sqlite. Ignored while
# autoscaling.enabled (the HorizontalPodAutoscaler sets the replicas).
replicaCount: 1

# symscan-server settings, written to the ConfigMap's server.conf ("name = value" lines,
# mounted at /etc/symscan/server.conf). `symscan-server --help` explains each one.
server:
  # gRPC port (container port "grpc"): listen = 0.0.0.0:PORT, TLS when tls.existingSecret is set.
  port: 50051
  # Plaintext port (container port "health") that serves only grpc.health.v1.Health, for the
  # probes: health-listen = 0.0.0.0:PORT. Kubelet gRPC probes do not speak TLS and send no
  # token; every other RPC is UNIMPLEMENTED there. Not part of the Service.
  healthPort: 8081
  # Jobs run at once.
  workers: 1
  # Engine threads per job; 0 = the node's cores / workers (a container sees every core of
  # its node, so set this to the CPUs requested below on shared nodes).
  threadsPerJob: 0
  # Queued jobs before SubmitJob answers RESOURCE_EXHAUSTED.
  queueBound: 1000
  # Largest upload (bytes; 16 GiB) and most points a scan may declare.
  maxUploadBytes: 17179869184
  maxPoints: 2000000000
  # Finished jobs, results and unused uploads are deleted after this long.
  retentionHours: 168
  # On SIGTERM running jobs get this long to finish, then are requeued. The pod's
  # terminationGracePeriodSeconds is this plus 30.
  graceSeconds: 30
  # Threads doing the store and file work of RPCs.
  handlerThreads: 4
  # A claimed job whose replica has not renewed its lease for this long is requeued (by any
  # replica with store.type=postgresql).
  leaseSeconds: 30
  # store.type=postgresql: connections to PostgreSQL per replica.
  storePool: 8
  # trace, debug, info, warn or error.
  logLevel: info
  # Directory (inside the container) that SubmitJob.server_path is resolved in; empty
  # refuses server paths. Mount the scans there with extraVolumes / extraVolumeMounts.
  dataRoot: ""

# The bearer token clients must send (authorization: Bearer TOKEN), given to the server as
# SYMSCAN_TOKEN from a Secret. symscan-server refuses to start with a token and no TLS unless
# insecure=true, so auth.enabled=true needs tls.existingSecret or insecure=true: the templates
# fail otherwise.
auth:
  enabled: true
  # A Secret you create, e.g.
  #   kubectl create secret generic symscan-token --from-literal=token="$(openssl rand -hex 32)"
  # Used when auth.token is empty. The pod does not start until it exists.
  existingSecret: symscan-token
  existingSecretKey: token
  # Alternatively the token itself: the chart then creates a Secret <fullname>-token with it
  # (the token is then stored in the release too).
  token: ""

# TLS on the gRPC port (server.port). The default expects a Secret symscan-tls; the pod does
# not start until it exists.
tls:
  # A Secret of type kubernetes.io/tls (keys tls.crt: PEM certificate chain, tls.key: PEM
  # key), mounted read-only at /etc/symscan-tls/server and given as tls-cert / tls-key, e.g.
  #   kubectl create secret tls symscan-tls --cert=server.crt --key=server.key
  # or a cert-manager Certificate with secretName symscan-tls. The certificate must name the
  # address clients connect to (the Service's DNS name, the ingress host). The server reads
  # it at start: restart the pod after renewal (kubectl rollout restart).
  # Empty: plaintext gRPC (then auth.enabled=true needs insecure=true).
  existingSecret: symscan-tls
  # mTLS: a Secret whose key clientCaSecretKey holds the PEM CA(s) that sign client
  # certificates, mounted read-only at /etc/symscan-tls/client-ca and given as tls-client-ca;
  # clients without such a certificate are refused. Needs tls.existingSecret. Empty: none.
  #   kubectl create secret generic symscan-client-ca --from-file=ca.crt=client-ca.crt
  clientCaSecret: ""
  clientCaSecretKey: ca.crt

# true: plaintext gRPC with a bearer token (insecure = true in server.conf), for clusters
# where TLS ends in front of the pod (an ingress, a service mesh sidecar). The token and all
# data then cross the network between that proxy and the pod in clear text. Needs
# tls.existingSecret empty; false (the default) with auth and no TLS fails to render.
insecure: false

# The data directory (data-dir = /var/lib/symscan): jobs.db (store.type=sqlite), uploads/,
# results/. With store.type=postgresql every replica mounts the same volume.
persistence:
  enabled: true
  # Use this PersistentVolumeClaim instead of creating one. With store.type=postgresql and
  # several replicas it must be ReadWriteMany; the chart cannot check an existing claim.
  existingClaim: ""
  # The created claim's access modes. ReadWriteOnce (or ReadWriteOncePod): one node, for
  # one replica. Several replicas (store.type=postgresql) need [ReadWriteMany] from a
  # StorageClass that provides it (NFS, CephFS, ...). store.type=sqlite refuses
  # ReadWriteMany: such volumes are typically NFS, where SQLite's locking is not reliable.
  accessModes:
    - ReadWriteOnce
  size: 50Gi
  # Empty: the cluster's default StorageClass.
  storageClassName: ""
  annotations: {}
  # Keep the claim (and the jobs) when the release is uninstalled.
  keep: true

service:
  type: ClusterIP
  port: 50051
  annotations: {}

# grpc.health.v1.Health probes on the plaintext server.healthPort. The startup and liveness
# probes ask for the server as a whole (service ""), readiness for "symscan.v1.Symscan". The
# server answers NOT_SERVING to all of them from the moment it receives SIGTERM.
probes:
  startup:
    periodSeconds: 2
    timeoutSeconds: 2
    # 2 s x 60: two minutes for opening the store (jobs.db, or the PostgreSQL schema
    # migration) and recovering interrupted jobs.
    failureThreshold: 60
  readiness:
    periodSeconds: 5
    timeoutSeconds: 2
    failureThreshold: 2
  liveness:
    periodSeconds: 10
    timeoutSeconds: 5
    failureThreshold: 6

resources:
  requests:
    cpu: "1"
    memory: 2Gi
  limits:
    memory: 8Gi

# Voluntary disruptions (node drains). maxUnavailable: 1 lets a drain evict one pod at a
# time (its running jobs get server.graceSeconds, then are requeued: with one replica they
# resume after the restart, with store.type=postgresql another replica takes them);
# maxUnavailable: 0 blocks drains until the budget is changed.
podDisruptionBudget:
  enabled: true
  maxUnavailable: 1
  # Or minAvailable (then set maxUnavailable to null).
  minAvailable: null

# A HorizontalPodAutoscaler on CPU. It needs store.type=postgresql and a shared data volume
# (as replicaCount > 1 does); enabling it fails with store.type=sqlite.
autoscaling:
  enabled: false
  minReplicas: 1
  maxReplicas: 4
  targetCPUUtilizationPercentage: 80

# The image's user symscan (uid/gid 10001).
podSecurityContext:
  runAsNonRoot: true
  runAsUser: 10001
  runAsGroup: 10001
  fsGroup: 10001
  fsGroupChangePolicy: OnRootMismatch
  seccompProfile:
    type: RuntimeDefault
securityContext:
  allowPrivilegeEscalation: false
  readOnlyRootFilesystem: true
  capabilities:
    drop: ["ALL"]

podAnnotations: {}
podLabels: {}
nodeSelector: {}
tolerations: []
affinity: {}
priorityClassName: ""
# Extra environment variables (SYMSCAN_<NAME> ones override server.conf).
extraEnv: []
extraVolumes: []
extraVolumeMounts: []
