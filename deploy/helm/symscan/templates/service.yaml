{{- include "symscan.validate" . }}
apiVersion: v1
kind: Service
metadata:
  name: {{ include "symscan.fullname" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
  {{- with .Values.service.annotations }}
  annotations:
    {{- toYaml . | nindent 4 }}
  {{- end }}
spec:
  type: {{ .Values.service.type }}
  selector:
    {{- include "symscan.selectorLabels" . | nindent 4 }}
  ports:
    - name: grpc
      port: {{ .Values.service.port }}
      targetPort: grpc
      protocol: TCP
      {{- if not .Values.tls.existingSecret }}
      # gRPC without TLS: HTTP/2 over cleartext.
      appProtocol: kubernetes.io/h2c
      {{- end }}
