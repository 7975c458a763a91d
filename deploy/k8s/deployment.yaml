# ArmPose replicas. Every replica is stateless for the unary calls; a TrackSequence
# session lives on the replica that accepted its stream (docs/DEPLOY.md).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: armpose
  labels:
    app.kubernetes.io/name: armpose
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: armpose
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: armpose
    spec:
      # > ARMPOSE_GRACE_S: in-flight calls and streams finish before the kill.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: armpose
          image: armpose:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            - name: ARMPOSE_HOST
              value: "0.0.0.0"
            # Plaintext in the pod network (TLS at the ingress/mesh, docs/SECURITY.md); for
            # TLS in the process set ARMPOSE_TLS_CERT/ARMPOSE_TLS_KEY from a secret instead.
            - name: ARMPOSE_INSECURE
              value: "1"
            - name: ARMPOSE_PORT
              value: "50051"
            - name: ARMPOSE_WORKERS
              value: "16"
            - name: ARMPOSE_GRACE_S
              value: "20"
            - name: NUMBA_CACHE_DIR
              value: /tmp/numba-cache
          # The kernels compile (or load from the numba cache) before the port opens.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 60
          # Ready = the ArmPose service itself answers SERVING (it turns NOT_SERVING
          # when the server starts its graceful stop, so no new calls are routed here).
          readinessProbe:
            grpc:
              port: 50051
              service: armpose.v1.ArmPose
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
