{{- include "symscan.validate" . }}
{{- if and .Values.persistence.enabled (not .Values.persistence.existingClaim) }}
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: {{ include "symscan.claimName" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
  {{- if or .Values.persistence.keep .Values.persistence.annotations }}
  annotations:
    {{- if .Values.persistence.keep }}
    helm.sh/resource-policy: keep
    {{- end }}
    {{- with .Values.persistence.annotations }}
    {{- toYaml . | nindent 4 }}
    {{- end }}
  {{- end }}
spec:
  {{- if has "ReadWriteMany" .Values.persistence.accessModes }}
  # Every replica mounts it: uploads and results of any job, served by any replica.
  {{- else if include "symscan.postgresql" . }}
  # One node mounts it: one replica.
  {{- else }}
  # One node mounts it: the embedded SQLite store belongs to one server.
  {{- end }}
  accessModes:
    {{- toYaml .Values.persistence.accessModes | nindent 4 }}
  {{- with .Values.persistence.storageClassName }}
  storageClassName: {{ . | quote }}
  {{- end }}
  resources:
    requests:
      storage: {{ .Values.persistence.size | quote }}
{{- end }}
