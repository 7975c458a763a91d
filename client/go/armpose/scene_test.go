package armpose_test

// TrackBody against a live server ($ARMPOSE_SERVER): a person standing still 2.5 m in
// front of the camera, facing it, arms hanging, projected here; the server must find
// the shoulders at that depth (shoulder width given) and the torso facing the camera.

import (
	"context"
	"math"
	"testing"

	pb "github.com/armpose/armpose/client/go/armposepb"
	"google.golang.org/grpc/codes"

	"github.com/armpose/armpose/client/go/armpose"
)

func standingBody(n int) (*pb.BodyKeypoints, [][3]float64) {
	joints := []string{"nose", "right_shoulder", "left_shoulder", "right_elbow", "left_elbow",
		"right_wrist", "left_wrist", "right_hip", "left_hip"}
	// Camera frame (x right, y down, z forward) [m]; the person's right is the camera's left.
	pts := [][3]float64{{0, -0.49, 2.4}, {-0.18, -0.25, 2.5}, {0.18, -0.25, 2.5}, {-0.22, 0.04, 2.48},
		{0.22, 0.04, 2.48}, {-0.20, 0.30, 2.35}, {0.20, 0.30, 2.35}, {-0.13, 0.25, 2.5}, {0.13, 0.25, 2.5}}
	body := &pb.BodyKeypoints{Joints: joints, FrameCount: uint32(n)}
	for i := 0; i < n; i++ {
		for _, p := range pts {
			body.PointsPx = append(body.PointsPx, 1400*p[0]/p[2]+960, 1400*p[1]/p[2]+540)
			body.Confidence = append(body.Confidence, 1)
		}
	}
	return body, pts
}

func TestTrackBody(t *testing.T) {
	c := client(t)
	body, pts := standingBody(20)
	width := 0.36
	req := &pb.TrackBodyRequest{Camera: &pb.Camera{FxPx: 1400, FyPx: 1400, CxPx: 960, CyPx: 540}, Body: body,
		Hints: &pb.SceneHints{ShoulderWidthM: &width}}
	res, err := c.TrackBody(context.Background(), req)
	if err != nil {
		t.Fatal(err)
	}
	if res.GetFrameCount() != 20 || len(res.GetArms()) != 2 {
		t.Fatalf("frames %d, arms %d", res.GetFrameCount(), len(res.GetArms()))
	}
	// Facing the camera: body axes (right, up, backwards) = (−x, −y, +z) of the camera.
	want := []float64{-1, 0, 0, 0, -1, 0, 0, 0, 1}
	for k, v := range res.GetRCameraBody()[:9] {
		if math.Abs(v-want[k]) > 0.02 {
			t.Fatalf("R_camera_body[%d] = %v, want %v", k, v, want[k])
		}
	}
	for _, arm := range res.GetArms() {
		s := arm.GetShoulderInCameraM()
		truth := pts[1]
		if arm.GetSide() == pb.ArmSide_ARM_SIDE_LEFT {
			truth = pts[2]
		}
		for k := 0; k < 3; k++ {
			if math.Abs(s[k]-truth[k]) > 0.02 {
				t.Fatalf("%v shoulder %v, want %v", arm.GetSide(), s[:3], truth)
			}
		}
		for i, slot := range arm.GetChosenSlot() {
			if slot < 0 {
				t.Fatalf("%v frame %d: no posture: %s", arm.GetSide(), i, arm.GetReason()[i])
			}
		}
	}
}

func TestTrackBodyBadField(t *testing.T) {
	c := client(t)
	body, _ := standingBody(5)
	body.Confidence = body.Confidence[:3]
	_, err := c.TrackBody(context.Background(), &pb.TrackBodyRequest{
		Camera: &pb.Camera{FxPx: 1400, FyPx: 1400, CxPx: 960, CyPx: 540}, Body: body})
	if armpose.Code(err) != codes.InvalidArgument || armpose.Field(err) != "body.confidence" {
		t.Fatalf("got %v (field %q)", err, armpose.Field(err))
	}
}
