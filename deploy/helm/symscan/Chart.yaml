apiVersion: v2
name: symscan
description: >-
  symscan-server, the partial symmetry detection gRPC service. By default one replica with
  the embedded SQLite job store on the chart's PersistentVolumeClaim; with a PostgreSQL
  store, any number of replicas on one ReadWriteMany data volume.
type: application
version: 0.2.0
appVersion: "0.1.0"
# Native gRPC probes (startup, readiness, liveness) are GA from Kubernetes 1.27.
kubeVersion: ">=1.27.0-0"
keywords:
  - grpc
  - point-cloud
  - symmetry
