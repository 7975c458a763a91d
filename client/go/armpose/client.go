// Package armpose is a thin Go client of the armpose.v1.ArmPose gRPC service: 3D arm
// postures from the 2D keypoints of a calibrated camera.
//
//	c, err := armpose.Dial("127.0.0.1:50051")
//	defer c.Close()
//	res, err := c.SolveFrame(ctx, &armposepb.SolveFrameRequest{...})
//	best := res.Candidates[0] // best first
//
// Units are the proto's: metres, radians, seconds, pixels. Errors are gRPC status
// errors; Violations(err) returns the BadRequest field violations the server sent.
package armpose

import (
	"context"
	"errors"
	"fmt"
	"io"
	"time"

	pb "github.com/armpose/armpose/client/go/armposepb"
	"google.golang.org/genproto/googleapis/rpc/errdetails"
	"google.golang.org/grpc"
	"google.golang.org/grpc/codes"
	"google.golang.org/grpc/credentials/insecure"
	healthpb "google.golang.org/grpc/health/grpc_health_v1"
	"google.golang.org/grpc/status"
)

// Client is a connection to an ArmPose server. It is safe for concurrent use.
type Client struct {
	conn *grpc.ClientConn
	// Stub is the generated client, for calls or options the wrapper does not cover.
	Stub pb.ArmPoseClient
	// Scene is the generated client of armpose.v1.ArmPoseScene (whole-body keypoints).
	Scene pb.ArmPoseSceneClient
	// Timeout is applied to every unary call whose context has no deadline; 0 = none.
	Timeout time.Duration
}

// Dial connects (lazily) to target, e.g. "127.0.0.1:50051". Without options the
// connection is insecure (plain TCP) and accepts answers up to 64 MiB.
func Dial(target string, opts ...grpc.DialOption) (*Client, error) {
	base := []grpc.DialOption{
		grpc.WithTransportCredentials(insecure.NewCredentials()),
		grpc.WithDefaultCallOptions(grpc.MaxCallRecvMsgSize(64<<20), grpc.MaxCallSendMsgSize(64<<20)),
	}
	conn, err := grpc.NewClient(target, append(base, opts...)...)
	if err != nil {
		return nil, fmt.Errorf("armpose: dial %s: %w", target, err)
	}
	return &Client{conn: conn, Stub: pb.NewArmPoseClient(conn), Scene: pb.NewArmPoseSceneClient(conn),
		Timeout: 30 * time.Second}, nil
}

// Close closes the connection.
func (c *Client) Close() error { return c.conn.Close() }

func (c *Client) ctx(ctx context.Context) (context.Context, context.CancelFunc) {
	if _, ok := ctx.Deadline(); ok || c.Timeout <= 0 {
		return ctx, func() {}
	}
	return context.WithTimeout(ctx, c.Timeout)
}

// WaitHealthy polls grpc.health.v1 until the server reports SERVING or ctx ends.
func (c *Client) WaitHealthy(ctx context.Context, service string) error {
	h := healthpb.NewHealthClient(c.conn)
	for {
		res, err := h.Check(ctx, &healthpb.HealthCheckRequest{Service: service}, grpc.WaitForReady(true))
		if err == nil && res.GetStatus() == healthpb.HealthCheckResponse_SERVING {
			return nil
		}
		select {
		case <-ctx.Done():
			if err == nil {
				err = fmt.Errorf("status %v", res.GetStatus())
			}
			return fmt.Errorf("armpose: server not healthy: %w", err)
		case <-time.After(50 * time.Millisecond):
		}
	}
}

// GetModel returns the arm model: DH table, lengths, limits, comfort posture, URDF.
func (c *Client) GetModel(ctx context.Context) (*pb.ArmModel, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	res, err := c.Stub.GetModel(ctx, &pb.GetModelRequest{})
	return res.GetModel(), err
}

// SolveFrame solves one frame: status and candidates, best first. A bad field fails
// the call with codes.InvalidArgument.
func (c *Client) SolveFrame(ctx context.Context, req *pb.SolveFrameRequest) (*pb.SolveFrameResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	return c.Stub.SolveFrame(ctx, req)
}

// SolveBatch solves N frames given as packed arrays; bad frames are in res.Errors.
func (c *Client) SolveBatch(ctx context.Context, req *pb.SolveBatchRequest) (*pb.SolveBatchResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	return c.Stub.SolveBatch(ctx, req)
}

// CheckMotion returns joint velocities, accelerations and violations of a trajectory.
func (c *Client) CheckMotion(ctx context.Context, req *pb.CheckMotionRequest) (*pb.CheckMotionResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	return c.Stub.CheckMotion(ctx, req)
}

// ForwardKinematics returns the elbow and wrist in the torso frame for q.
func (c *Client) ForwardKinematics(ctx context.Context, req *pb.ForwardKinematicsRequest) (*pb.ForwardKinematicsResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	return c.Stub.ForwardKinematics(ctx, req)
}

// Jacobian returns the 6x4 stacked linear Jacobian of elbow and wrist for q.
func (c *Client) Jacobian(ctx context.Context, req *pb.JacobianRequest) (*pb.JacobianResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	return c.Stub.Jacobian(ctx, req)
}

// TrackBody sends one person's whole-body keypoints (and hints); the server estimates
// the scene (shoulders, lengths, torso, swaps) and answers both arms' postures over the
// sequence (docs/TRACK.md). A bad field fails the call with codes.InvalidArgument.
func (c *Client) TrackBody(ctx context.Context, req *pb.TrackBodyRequest) (*pb.TrackBodyResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	return c.Scene.TrackBody(ctx, req)
}

// Tracker is one TrackSequence session (one stream). Send chunks of frames, read
// results with Recv until io.EOF. Send and Recv may run in different goroutines.
type Tracker struct {
	stream grpc.BidiStreamingClient[pb.TrackSequenceRequest, pb.TrackSequenceResponse]
}

// Track opens a tracking session and sends config as its first message. The session
// lasts as long as ctx (give it a deadline or cancel it to end the stream).
func (c *Client) Track(ctx context.Context, config *pb.TrackConfig) (*Tracker, error) {
	stream, err := c.Stub.TrackSequence(ctx)
	if err != nil {
		return nil, err
	}
	if err := stream.Send(&pb.TrackSequenceRequest{Config: config}); err != nil && !errors.Is(err, io.EOF) {
		return nil, err
	}
	return &Tracker{stream: stream}, nil
}

// Send sends a chunk of consecutive frames (frames.TimestampsS required).
func (t *Tracker) Send(frames *pb.FrameArrays) error {
	return t.stream.Send(&pb.TrackSequenceRequest{Frames: frames})
}

// CloseSend half-closes the stream: no more chunks; the remaining results follow.
func (t *Tracker) CloseSend() error { return t.stream.CloseSend() }

// Recv returns the next result message, io.EOF at the end of the session.
func (t *Tracker) Recv() (*pb.TrackSequenceResponse, error) { return t.stream.Recv() }

// TrackAll runs one whole session: sends every chunk (from a goroutine, so flow
// control cannot stall it), half-closes, and returns every response in order.
func (c *Client) TrackAll(ctx context.Context, config *pb.TrackConfig, chunks []*pb.FrameArrays) ([]*pb.TrackSequenceResponse, error) {
	ctx, cancel := c.ctx(ctx)
	defer cancel()
	t, err := c.Track(ctx, config)
	if err != nil {
		return nil, err
	}
	go func() {
		for _, chunk := range chunks {
			if t.Send(chunk) != nil {
				break // the stream broke: Recv reports why
			}
		}
		_ = t.CloseSend()
	}()
	var out []*pb.TrackSequenceResponse
	for {
		res, err := t.Recv()
		if errors.Is(err, io.EOF) {
			return out, nil
		}
		if err != nil {
			return out, err
		}
		out = append(out, res)
	}
}

// Code returns the gRPC status code of an error from this package (codes.OK for nil).
func Code(err error) codes.Code { return status.Code(err) }

// Violations returns the google.rpc.BadRequest field violations attached to err.
func Violations(err error) []*errdetails.BadRequest_FieldViolation {
	st, ok := status.FromError(err)
	if !ok {
		return nil
	}
	var out []*errdetails.BadRequest_FieldViolation
	for _, d := range st.Details() {
		if br, ok := d.(*errdetails.BadRequest); ok {
			out = append(out, br.GetFieldViolations()...)
		}
	}
	return out
}

// Field returns the first BadRequest field path of err ("" when there is none).
func Field(err error) string {
	if v := Violations(err); len(v) > 0 {
		return v[0].GetField()
	}
	return ""
}
