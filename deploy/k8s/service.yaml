# Headless Service: DNS answers one A record per ready pod, so a gRPC client with
# round_robin over dns:///armpose-headless.<namespace>.svc.cluster.local:50051 balances
# calls itself (a ClusterIP would pin each HTTP/2 connection, i.e. every call, to one pod).
apiVersion: v1
kind: Service
metadata:
  name: armpose-headless
  labels:
    app.kubernetes.io/name: armpose
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: armpose
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
