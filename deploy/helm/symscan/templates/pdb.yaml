{{- include "symscan.validate" . }}
{{- if .Values.podDisruptionBudget.enabled }}
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: {{ include "symscan.fullname" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
spec:
  {{- $min := .Values.podDisruptionBudget.minAvailable }}
  {{- $max := .Values.podDisruptionBudget.maxUnavailable }}
  {{- if and (not (kindIs "invalid" $min)) (not (kindIs "invalid" $max)) }}
  {{- fail "podDisruptionBudget: set one of minAvailable and maxUnavailable, the other to null" }}
  {{- else if not (kindIs "invalid" $min) }}
  minAvailable: {{ $min }}
  {{- else if not (kindIs "invalid" $max) }}
  maxUnavailable: {{ $max }}
  {{- else }}
  {{- fail "podDisruptionBudget.enabled=true needs minAvailable or maxUnavailable" }}
  {{- end }}
  selector:
    matchLabels:
      {{- include "symscan.selectorLabels" . | nindent 6 }}
{{- end }}
