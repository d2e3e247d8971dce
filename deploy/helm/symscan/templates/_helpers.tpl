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

{{/*
Checks of combinations the schema cannot express, included by every template so that any
render fails on them. The job store is an embedded SQLite file (jobs.db) that one process
opens: two pods on one data directory would run each other's jobs and corrupt its state.
*/}}
{{- define "symscan.validate" -}}
{{- if ne .Values.store.type "sqlite" }}
{{- fail (printf "store.type=%q: symscan-server has only the embedded sqlite store" .Values.store.type) }}
{{- end }}
{{- if gt (int .Values.replicaCount) 1 }}
{{- fail (printf "replicaCount=%d: with store.type=sqlite (jobs.db in the data directory, opened by one process) symscan-server runs as one replica per data directory; use replicaCount 0 or 1, or install another release with its own volume" (int .Values.replicaCount)) }}
{{- end }}
{{- if .Values.autoscaling.enabled }}
{{- fail "autoscaling.enabled=true: a HorizontalPodAutoscaler adds replicas, and with store.type=sqlite symscan-server runs as one replica per data directory" }}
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
