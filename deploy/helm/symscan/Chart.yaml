apiVersion: v2
name: symscan
description: >-
  symscan-server, the partial symmetry detection gRPC service. One replica per data
  directory: the job store is an embedded SQLite file on the chart's PersistentVolumeClaim.
type: application
version: 0.1.0
appVersion: "0.1.0"
# Native gRPC probes (startup, readiness, liveness) are GA from Kubernetes 1.27.
kubeVersion: ">=1.27.0-0"
keywords:
  - grpc
  - point-cloud
  - symmetry
