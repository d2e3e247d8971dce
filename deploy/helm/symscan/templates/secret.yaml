{{- include "symscan.validate" . }}
{{- if and .Values.auth.enabled .Values.auth.token }}
apiVersion: v1
kind: Secret
metadata:
  name: {{ include "symscan.tokenSecretName" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
type: Opaque
data:
  token: {{ .Values.auth.token | b64enc | quote }}
{{- end }}
