{{- include "symscan.validate" . }}
{{- /* For tests only: the store URL of store.url, whose password is then in the release too.
       Otherwise the Secret store.existingSecret is made outside the chart. */}}
{{- if and (include "symscan.postgresql" .) .Values.store.url (not .Values.store.existingSecret) }}
apiVersion: v1
kind: Secret
metadata:
  name: {{ include "symscan.storeSecretName" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
type: Opaque
data:
  {{ .Values.store.secretKey }}: {{ .Values.store.url | b64enc | quote }}
{{- end }}
