{{/* Chart name, truncated to the 63 characters of a DNS label. */}}
{{- define "symscan.name" -}}
{{- default .Chart.Name .Values.nameOverride | trunc 63 | trimSuffix "-" }}
{{- end }}

{{/* Fully qualified name: the release name, with the chart name unless it already holds it. */}}
{{- define "symscan.fullname" -}}
{{- if .Values.fullnameOverride }}
{{- .Values.fullnameOverride | trunc 63 | trimSuffix "-" }}
{{- else }}
{{- $name := default .Chart.Name .Values.nameOverride }}
{{- if contains $name .Release.Name }}
{{- .Release.Name | trunc 63 | trimSuffix "-" }}
{{- else }}
{{- printf "%s-%s" .Release.Name $name | trunc 63 | trimSuffix "-" }}
{{- end }}
{{- end }}
{{- end }}

{{- define "symscan.chart" -}}
{{- printf "%s-%s" .Chart.Name .Chart.Version | replace "+" "_" | trunc 63 | trimSuffix "-" }}
{{- end }}

{{- define "symscan.selectorLabels" -}}
app.kubernetes.io/name: {{ include "symscan.name" . }}
app.kubernetes.io/instance: {{ .Release.Name }}
{{- end }}

{{- define "symscan.labels" -}}
helm.sh/chart: {{ include "symscan.chart" . }}
{{ include "symscan.selectorLabels" . }}
app.kubernetes.io/version: {{ .Chart.AppVersion | quote }}
app.kubernetes.io/component: server
app.kubernetes.io/managed-by: {{ .Release.Service }}
{{- end }}

{{- define "symscan.image" -}}
{{- printf "%s:%s" .Values.image.repository (default .Chart.AppVersion .Values.image.tag) }}
{{- end }}

{{/* The Secret holding the token, and its key. */}}
{{- define "symscan.tokenSecretName" -}}
{{- if .Values.auth.token }}
{{- printf "%s-token" (include "symscan.fullname" .) | trunc 63 | trimSuffix "-" }}
{{- else }}
{{- .Values.auth.existingSecret }}
{{- end }}
{{- end }}

{{- define "symscan.tokenSecretKey" -}}
{{- if .Values.auth.token }}token{{ else }}{{ .Values.auth.existingSecretKey }}{{ end }}
{{- end }}

{{- define "symscan.claimName" -}}
{{- default (printf "%s-data" (include "symscan.fullname" .)) .Values.persistence.existingClaim }}
{{- end }}

{{- define "symscan.postgresql" -}}
{{- if eq .Values.store.type "postgresql" }}true{{ end }}
{{- end }}

{{/* More than one pod may run: replicaCount above 1, or an autoscaler. */}}
{{- define "symscan.multiReplica" -}}
{{- if or (gt (int .Values.replicaCount) 1) .Values.autoscaling.enabled }}true{{ end }}
{{- end }}

{{/* The data volume is mounted by several pods at once: postgresql with a ReadWriteMany
claim of the chart, or with several replicas (on an existing claim, which symscan.validate
then takes to be shared). The Deployment then rolls updates instead of recreating. */}}
{{- define "symscan.sharedData" -}}
{{- if and (include "symscan.postgresql" .) .Values.persistence.enabled }}
{{- if or (include "symscan.multiReplica" .) (and (not .Values.persistence.existingClaim) (has "ReadWriteMany" .Values.persistence.accessModes)) }}true{{ end }}
{{- end }}
{{- end }}

{{/* The Secret holding the PostgreSQL store URL (env SYMSCAN_STORE). */}}
{{- define "symscan.storeSecretName" -}}
{{- if .Values.store.existingSecret }}
{{- .Values.store.existingSecret }}
{{- else }}
{{- printf "%s-store" (include "symscan.fullname" .) | trunc 63 | trimSuffix "-" }}
{{- end }}
{{- end }}

{{/*
Checks of combinations the schema cannot express, included by every template so that any
render fails on them. With store.type=sqlite the job store is jobs.db in the data directory,
which one process opens (a second server on the file is refused at start): one replica. With
store.type=postgresql any number of replicas share the database, and they must share the data
directory too (uploads and results live there, and any replica serves any job).
*/}}
{{- define "symscan.validate" -}}
{{- $replicas := int .Values.replicaCount }}
{{- if eq .Values.store.type "sqlite" }}
{{- if or .Values.store.existingSecret .Values.store.url }}
{{- fail "store.existingSecret and store.url give a PostgreSQL store: set store.type=postgresql with them, or leave both empty for the sqlite store" }}
{{- end }}
{{- if gt $replicas 1 }}
{{- fail (printf "replicaCount=%d: with store.type=sqlite (jobs.db in the data directory, opened by one process) symscan-server runs as one replica per data directory; use replicaCount 0 or 1, or store.type=postgresql with a ReadWriteMany data volume for several replicas" $replicas) }}
{{- end }}
{{- if .Values.autoscaling.enabled }}
{{- fail "autoscaling.enabled=true: a HorizontalPodAutoscaler adds replicas, and with store.type=sqlite symscan-server runs as one replica per data directory; use store.type=postgresql with a ReadWriteMany data volume to autoscale" }}
{{- end }}
{{- if and .Values.persistence.enabled (not .Values.persistence.existingClaim) (has "ReadWriteMany" .Values.persistence.accessModes) }}
{{- fail "persistence.accessModes has ReadWriteMany with store.type=sqlite: such volumes are typically NFS, where SQLite's file locking is not reliable, and only one replica may open jobs.db anyway; use ReadWriteOnce, or store.type=postgresql" }}
{{- end }}
{{- else }}
{{- if and (not .Values.store.existingSecret) (not .Values.store.url) }}
{{- fail "store.type=postgresql needs store.existingSecret: a Secret whose key store.secretKey (default url) holds postgresql://USER:PASSWORD@HOST:PORT/DB, e.g. kubectl create secret generic symscan-store --from-literal=url=...; or, for tests only, store.url" }}
{{- end }}
{{- if and .Values.store.existingSecret .Values.store.url }}
{{- fail (printf "store.existingSecret=%q and store.url are both set: give the URL in one place (the Secret; store.url is for tests)" .Values.store.existingSecret) }}
{{- end }}
{{- if include "symscan.multiReplica" . }}
{{- $what := ternary "autoscaling.enabled=true" (printf "replicaCount=%d" $replicas) .Values.autoscaling.enabled }}
{{- if not .Values.persistence.enabled }}
{{- fail (printf "%s with persistence.enabled=false: every replica needs the same data directory (uploads and results), but each pod would get an emptyDir of its own; enable persistence with persistence.accessModes={ReadWriteMany}" $what) }}
{{- end }}
{{- if and (not .Values.persistence.existingClaim) (not (has "ReadWriteMany" .Values.persistence.accessModes)) }}
{{- fail (printf "%s with store.type=postgresql: every replica mounts the same data directory, but persistence.accessModes=%v mounts on one node only; set persistence.accessModes={ReadWriteMany} with a StorageClass that provides it (NFS, CephFS, ...), or persistence.existingClaim (a ReadWriteMany claim)" $what .Values.persistence.accessModes) }}
{{- end }}
{{- end }}
{{- end }}
{{- if and .Values.autoscaling.enabled (gt (int .Values.autoscaling.minReplicas) (int .Values.autoscaling.maxReplicas)) }}
{{- fail (printf "autoscaling.minReplicas=%d exceeds autoscaling.maxReplicas=%d" (int .Values.autoscaling.minReplicas) (int .Values.autoscaling.maxReplicas)) }}
{{- end }}
{{- if and .Values.auth.enabled (not .Values.auth.token) (not .Values.auth.existingSecret) }}
{{- fail "auth.enabled=true needs auth.existingSecret (a Secret with the token) or auth.token; set auth.enabled=false to serve without a token" }}
{{- end }}
{{- /* symscan-server refuses a token without TLS unless insecure = true. */}}
{{- if and .Values.auth.enabled (not .Values.tls.existingSecret) (not .Values.insecure) }}
{{- fail "auth.enabled=true without TLS: symscan-server does not start with a bearer token on a plaintext port. Set tls.existingSecret (a kubernetes.io/tls Secret with tls.crt and tls.key), or insecure=true where TLS ends in front of the pod (ingress, service mesh; the token then crosses the network to the pod in clear text), or auth.enabled=false" }}
{{- end }}
{{- if and .Values.insecure .Values.tls.existingSecret }}
{{- fail (printf "insecure=true is for a pod without TLS, but tls.existingSecret=%q serves TLS: set tls.existingSecret=\"\" (TLS ends in front of the pod) or insecure=false" .Values.tls.existingSecret) }}
{{- end }}
{{- if and .Values.tls.clientCaSecret (not .Values.tls.existingSecret) }}
{{- fail "tls.clientCaSecret (mTLS) needs tls.existingSecret: client certificates are checked over TLS only" }}
{{- end }}
{{- if eq (int .Values.server.healthPort) (int .Values.server.port) }}
{{- fail (printf "server.healthPort=%d is server.port: the plaintext health port needs a port of its own" (int .Values.server.healthPort)) }}
{{- end }}
{{- end }}
