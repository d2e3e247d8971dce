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
    # Plaintext, grpc.health.v1.Health only: the kubelet's probes.
    health-listen = 0.0.0.0:{{ .Values.server.healthPort }}
    {{- if .Values.tls.existingSecret }}
    # Secret {{ .Values.tls.existingSecret }} (kubernetes.io/tls).
    tls-cert = /etc/symscan-tls/server/tls.crt
    tls-key = /etc/symscan-tls/server/tls.key
    {{- with .Values.tls.clientCaSecret }}
    # mTLS: clients need a certificate signed by a CA of Secret {{ . }}.
    tls-client-ca = /etc/symscan-tls/client-ca/ca.crt
    {{- end }}
    {{- end }}
    {{- if .Values.insecure }}
    # insecure=true: the bearer token is accepted over plaintext (TLS ends in front of the pod).
    insecure = true
    {{- end }}
    {{- if include "symscan.postgresql" . }}
    # store: PostgreSQL, from env SYMSCAN_STORE (Secret {{ include "symscan.storeSecretName" . }}, key {{ .Values.store.secretKey }}).
    # Every replica uses this data-dir on the same volume (claim {{ include "symscan.claimName" . }}).
    store-pool = {{ .Values.server.storePool }}
    {{- end }}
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
    lease-seconds = {{ .Values.server.leaseSeconds }}
    log-level = {{ .Values.server.logLevel }}
