# A farm: three symscan-server replicas on one PostgreSQL job store and one shared data
# volume. deploy/manifests/symscan-postgresql.yaml is this file's render (deploy/check.sh
# --update regenerates it):
#   helm install symscan deploy/helm/symscan -n symscan -f deploy/helm/values-postgresql.yaml
# Needs, besides the Secrets symscan-token and symscan-tls of the default values:
#   kubectl -n symscan create secret generic symscan-store \
#     --from-literal=url='postgresql://symscan:PASSWORD@db.example.org:5432/symscan'
# (PostgreSQL 15 or later; the role owns the database: the server creates and migrates its
# tables at start), and a StorageClass that provides ReadWriteMany volumes (NFS, CephFS, ...)
# writable by uid/gid 10001.
store:
  type: postgresql
  existingSecret: symscan-store
  secretKey: url

replicaCount: 3

persistence:
  # Every replica mounts the same uploads/ and results/.
  accessModes:
    - ReadWriteMany
  # A ReadWriteMany class of the cluster (e.g. nfs-csi); empty = the default class, which
  # must then provide ReadWriteMany.
  storageClassName: ""
  size: 200Gi

# Spread the replicas over nodes where possible, so that a node failure stops one of them.
affinity:
  podAntiAffinity:
    preferredDuringSchedulingIgnoredDuringExecution:
      - weight: 100
        podAffinityTerm:
          topologyKey: kubernetes.io/hostname
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: symscan
              app.kubernetes.io/instance: symscan
