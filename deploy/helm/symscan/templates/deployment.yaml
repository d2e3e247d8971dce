{{- include "symscan.validate" . }}
apiVersion: apps/v1
kind: Deployment
metadata:
  name: {{ include "symscan.fullname" . }}
  labels:
    {{- include "symscan.labels" . | nindent 4 }}
spec:
  {{- if not .Values.autoscaling.enabled }}
  {{- if include "symscan.postgresql" . }}
  # Replicas sharing the PostgreSQL store and the data volume.
  {{- else }}
  # 0 or 1 (symscan.validate): one server per data directory with the sqlite store.
  {{- end }}
  replicas: {{ .Values.replicaCount }}
  {{- else }}
  # No replicas field: the HorizontalPodAutoscaler sets them.
  {{- end }}
  strategy:
    {{- if include "symscan.sharedData" . }}
    # The data volume is shared: a new pod joins before an old one drains (its running jobs
    # are requeued and another replica takes them).
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
    {{- else if include "symscan.postgresql" . }}
    # Recreate: the data volume mounts on one node, so the old pod releases it first.
    type: Recreate
    {{- else }}
    # Recreate, never RollingUpdate: the old pod stops (and releases jobs.db) before the new one starts.
    type: Recreate
    {{- end }}
  revisionHistoryLimit: 3
  selector:
    matchLabels:
      {{- include "symscan.selectorLabels" . | nindent 6 }}
  template:
    metadata:
      labels:
        {{- include "symscan.labels" . | nindent 8 }}
        {{- with .Values.podLabels }}
        {{- toYaml . | nindent 8 }}
        {{- end }}
      annotations:
        # Restarts the pod when server.conf changes.
        checksum/config: {{ include (print $.Template.BasePath "/configmap.yaml") . | sha256sum }}
        {{- with .Values.podAnnotations }}
        {{- toYaml . | nindent 8 }}
        {{- end }}
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      {{- with .Values.imagePullSecrets }}
      imagePullSecrets:
        {{- toYaml . | nindent 8 }}
      {{- end }}
      {{- with .Values.priorityClassName }}
      priorityClassName: {{ . }}
      {{- end }}
      securityContext:
        {{- toYaml .Values.podSecurityContext | nindent 8 }}
      # SIGTERM: the server reports NOT_SERVING, gives running jobs server.graceSeconds, then
      # stops; the extra 30 s cover the gRPC shutdown before the kubelet sends SIGKILL.
      terminationGracePeriodSeconds: {{ add (ceil .Values.server.graceSeconds | int) 30 }}
      containers:
        - name: server
          image: {{ include "symscan.image" . | quote }}
          imagePullPolicy: {{ .Values.image.pullPolicy }}
          args: ["--config", "/etc/symscan/server.conf"]
          ports:
            # gRPC{{ if .Values.tls.existingSecret }} over TLS{{ else }}, plaintext{{ end }}.
            - name: grpc
              containerPort: {{ .Values.server.port }}
              protocol: TCP
            # Plaintext grpc.health.v1.Health only, for the probes.
            - name: health
              containerPort: {{ .Values.server.healthPort }}
              protocol: TCP
          env:
            # The CLI in the image: `kubectl exec ... -- symscan health` asks the health port.
            - name: SYMSCAN_SERVER
              value: "127.0.0.1:{{ .Values.server.healthPort }}"
            {{- if .Values.auth.enabled }}
            - name: SYMSCAN_TOKEN
              valueFrom:
                secretKeyRef:
                  name: {{ include "symscan.tokenSecretName" . }}
                  key: {{ include "symscan.tokenSecretKey" . }}
            {{- end }}
            {{- if include "symscan.postgresql" . }}
            # store = postgresql://USER:PASSWORD@HOST:PORT/DB: it holds a password, so it comes
            # from a Secret and never from server.conf.
            - name: SYMSCAN_STORE
              valueFrom:
                secretKeyRef:
                  name: {{ include "symscan.storeSecretName" . }}
                  key: {{ .Values.store.secretKey }}
            # The lease owner name of this replica: the pod name, unique among the replicas.
            - name: SYMSCAN_REPLICA_ID
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            {{- end }}
            {{- with .Values.extraEnv }}
            {{- toYaml . | nindent 12 }}
            {{- end }}
          # gRPC probes on the plaintext health port: the kubelet does not speak TLS to them.
          startupProbe:
            grpc:
              port: {{ .Values.server.healthPort }}
            periodSeconds: {{ .Values.probes.startup.periodSeconds }}
            timeoutSeconds: {{ .Values.probes.startup.timeoutSeconds }}
            failureThreshold: {{ .Values.probes.startup.failureThreshold }}
          readinessProbe:
            grpc:
              port: {{ .Values.server.healthPort }}
              service: symscan.v1.Symscan
            periodSeconds: {{ .Values.probes.readiness.periodSeconds }}
            timeoutSeconds: {{ .Values.probes.readiness.timeoutSeconds }}
            failureThreshold: {{ .Values.probes.readiness.failureThreshold }}
          livenessProbe:
            grpc:
              port: {{ .Values.server.healthPort }}
            periodSeconds: {{ .Values.probes.liveness.periodSeconds }}
            timeoutSeconds: {{ .Values.probes.liveness.timeoutSeconds }}
            failureThreshold: {{ .Values.probes.liveness.failureThreshold }}
          resources:
            {{- toYaml .Values.resources | nindent 12 }}
          securityContext:
            {{- toYaml .Values.securityContext | nindent 12 }}
          volumeMounts:
            - name: data
              mountPath: /var/lib/symscan
            - name: config
              mountPath: /etc/symscan
              readOnly: true
            # SQLite's temporary files; the root file system is read-only.
            - name: tmp
              mountPath: /tmp
            {{- if .Values.tls.existingSecret }}
            - name: tls
              mountPath: /etc/symscan-tls/server
              readOnly: true
            {{- end }}
            {{- if .Values.tls.clientCaSecret }}
            - name: tls-client-ca
              mountPath: /etc/symscan-tls/client-ca
              readOnly: true
            {{- end }}
            {{- with .Values.extraVolumeMounts }}
            {{- toYaml . | nindent 12 }}
            {{- end }}
      volumes:
        - name: data
          {{- if .Values.persistence.enabled }}
          persistentVolumeClaim:
            claimName: {{ include "symscan.claimName" . }}
          {{- else }}
          # persistence.enabled=false: jobs and results are lost when the pod goes.
          emptyDir: {}
          {{- end }}
        - name: config
          configMap:
            name: {{ include "symscan.fullname" . }}
        - name: tmp
          emptyDir: {}
        {{- if .Values.tls.existingSecret }}
        # tls-cert and tls-key of server.conf; readable by the pod's group (fsGroup) only.
        - name: tls
          secret:
            secretName: {{ .Values.tls.existingSecret }}
            defaultMode: 0440
            items:
              - key: tls.crt
                path: tls.crt
              - key: tls.key
                path: tls.key
        {{- end }}
        {{- if .Values.tls.clientCaSecret }}
        # tls-client-ca of server.conf (mTLS).
        - name: tls-client-ca
          secret:
            secretName: {{ .Values.tls.clientCaSecret }}
            defaultMode: 0440
            items:
              - key: {{ .Values.tls.clientCaSecretKey }}
                path: ca.crt
        {{- end }}
        {{- with .Values.extraVolumes }}
        {{- toYaml . | nindent 8 }}
        {{- end }}
      {{- with .Values.nodeSelector }}
      nodeSelector:
        {{- toYaml . | nindent 8 }}
      {{- end }}
      {{- with .Values.affinity }}
      affinity:
        {{- toYaml . | nindent 8 }}
      {{- end }}
      {{- with .Values.tolerations }}
      tolerations:
        {{- toYaml . | nindent 8 }}
      {{- end }}
