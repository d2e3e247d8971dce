{{- include "symscan.validate" . }}
apiVersion: v1
kind: ConfigMap
metadata:
  name: {{ include "symscan.fullname" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
data:
  # symscan-server settings ("name = value"); SYMSCAN_<NAME> variables and flags win over them.
  server.conf: |
    listen = 0.0.0.0:{{ .Values.server.port }}
    data-dir = /var/lib/symscan
    {{- with .Values.server.dataRoot }}
    data-root = {{ . }}
    {{- end }}
    workers = {{ .Values.server.workers }}
    threads-per-job = {{ .Values.server.threadsPerJob }}
    queue-bound = {{ .Values.server.queueBound | int64 }}
    max-upload-bytes = {{ .Values.server.maxUploadBytes | int64 }}
    max-points = {{ .Values.server.maxPoints | int64 }}
    retention-hours = {{ .Values.server.retentionHours }}
    grace-seconds = {{ .Values.server.graceSeconds }}
    handler-threads = {{ .Values.server.handlerThreads }}
    log-level = {{ .Values.server.logLevel }}
