package armpose_test

// Sends every shared TrackBody vector (tests/vectors/track_body/*.json, made by
// tools/gen_track_vectors.py) to the server at $ARMPOSE_SERVER: the request is proto3
// JSON (protojson); the answer must be within the vector's tolerances (shoulders,
// lengths, torso rotation, chosen elbow and wrist) with the same statuses, swaps and
// frames without a posture, or the call must fail with the vector's code naming its field.

import (
	"context"
	"encoding/json"
	"math"
	"path/filepath"
	"slices"
	"testing"

	"google.golang.org/grpc/codes"
	"google.golang.org/protobuf/encoding/protojson"

	"github.com/armpose/armpose/client/go/armpose"
	pb "github.com/armpose/armpose/client/go/armposepb"
)

type trackVector struct {
	Name     string          `json:"name"`
	Request  json.RawMessage `json:"request"`
	Expected *struct {
		FrameCount  uint32      `json:"frame_count"`
		Swapped     []uint32    `json:"swapped"`
		RCameraBody [][]float64 `json:"r_camera_body"`
		Arms        []struct {
			Side              string      `json:"side"`
			UpperArmM         float64     `json:"upper_arm_m"`
			ForearmM          float64     `json:"forearm_m"`
			ShoulderInCameraM [][]float64 `json:"shoulder_in_camera_m"`
			Status            []int32     `json:"status"`
			ElbowInCameraM    [][]float64 `json:"elbow_in_camera_m"` // nil rows: no posture
			WristInCameraM    [][]float64 `json:"wrist_in_camera_m"`
		} `json:"arms"`
	} `json:"expected"`
	Tolerance struct {
		ShoulderM   float64 `json:"shoulder_m"`
		LengthM     float64 `json:"length_m"`
		PointM      float64 `json:"point_m"`
		RotationDeg float64 `json:"rotation_deg"`
	} `json:"tolerance"`
	ExpectedError *struct {
		GrpcCode string `json:"grpc_code"`
		Field    string `json:"field"`
	} `json:"expected_error"`
}

func loadTrackVectors(t *testing.T) []trackVector {
	t.Helper()
	dir := filepath.Join(vectorsDir(), "track_body")
	names, files := readIndexed(t, dir)
	var out []trackVector
	for i, b := range files {
		var v trackVector
		if err := json.Unmarshal(b, &v); err != nil {
			t.Fatalf("%s: %v", names[i], err)
		}
		out = append(out, v)
	}
	if len(out) < 4 {
		t.Fatalf("only %d TrackBody vectors in %s", len(out), dir)
	}
	return out
}

// rotationDeg is the distance of two row-major rotations as an angle [deg]: |A − B|_F / √2
// [rad] (= 2 sin(θ/2) ≈ θ for the rotation θ between them; tools/gen_track_vectors.py).
func rotationDeg(a, b []float64) float64 {
	sq := 0.0
	for k := 0; k < 9; k++ {
		sq += (a[k] - b[k]) * (a[k] - b[k])
	}
	return math.Sqrt(sq/2) * 180 / math.Pi
}

// points checks N·3 values against N rows (nil: no posture, NaN expected) within tol [m].
func points(t *testing.T, path string, got []float64, want [][]float64, tol float64) {
	t.Helper()
	if len(got) != 3*len(want) {
		t.Errorf("%s: %d values, want %d", path, len(got), 3*len(want))
		return
	}
	for i, w := range want {
		g := got[3*i : 3*i+3]
		none := math.IsNaN(g[0]) || math.IsNaN(g[1]) || math.IsNaN(g[2])
		if w == nil || none {
			if (w == nil) != none {
				t.Errorf("%s[%d]: got %v, want %v", path, i, g, w)
			}
			continue
		}
		if d := math.Sqrt((g[0]-w[0])*(g[0]-w[0]) + (g[1]-w[1])*(g[1]-w[1]) + (g[2]-w[2])*(g[2]-w[2])); d > tol {
			t.Errorf("%s[%d]: %.3g m off > %g", path, i, d, tol)
		}
	}
}

func TestTrackBodyVectors(t *testing.T) {
	vectors := loadTrackVectors(t)
	c := client(t)
	for _, v := range vectors {
		t.Run(v.Name, func(t *testing.T) {
			req := &pb.TrackBodyRequest{}
			if err := protojson.Unmarshal(v.Request, req); err != nil {
				t.Fatalf("request: %v", err)
			}
			res, err := c.TrackBody(context.Background(), req)
			if v.ExpectedError != nil {
				var code codes.Code
				if e := code.UnmarshalJSON([]byte(`"` + v.ExpectedError.GrpcCode + `"`)); e != nil {
					t.Fatal(e)
				}
				if armpose.Code(err) != code || armpose.Field(err) != v.ExpectedError.Field {
					t.Fatalf("got %v (field %q), want %s naming %q", err, armpose.Field(err), code, v.ExpectedError.Field)
				}
				return
			}
			if err != nil {
				t.Fatal(err)
			}
			want, tol := v.Expected, v.Tolerance
			if res.GetFrameCount() != want.FrameCount || len(res.GetArms()) != len(want.Arms) ||
				len(res.GetRCameraBody()) != 9*int(want.FrameCount) {
				t.Fatalf("frames %d, arms %d, want %d and %d", res.GetFrameCount(), len(res.GetArms()), want.FrameCount, len(want.Arms))
			}
			if !slices.Equal(res.GetSwapped(), want.Swapped) {
				t.Errorf("swapped %v, want %v", res.GetSwapped(), want.Swapped)
			}
			for i, r := range want.RCameraBody {
				if d := rotationDeg(res.GetRCameraBody()[9*i:9*i+9], r); d > tol.RotationDeg {
					t.Errorf("frame %d: r_camera_body %.3g deg off > %g", i, d, tol.RotationDeg)
				}
			}
			for k, arm := range res.GetArms() {
				w := want.Arms[k]
				if arm.GetSide().String() != w.Side {
					t.Fatalf("arm %d: %v, want %s", k, arm.GetSide(), w.Side)
				}
				if math.Abs(arm.GetUpperArmM()-w.UpperArmM) > tol.LengthM || math.Abs(arm.GetForearmM()-w.ForearmM) > tol.LengthM {
					t.Errorf("%s lengths %v %v, want %v %v", w.Side, arm.GetUpperArmM(), arm.GetForearmM(), w.UpperArmM, w.ForearmM)
				}
				if !slices.Equal(arm.GetStatus(), w.Status) {
					t.Errorf("%s status %v, want %v", w.Side, arm.GetStatus(), w.Status)
				}
				points(t, w.Side+".shoulder_in_camera_m", arm.GetShoulderInCameraM(), w.ShoulderInCameraM, tol.ShoulderM)
				points(t, w.Side+".elbow_in_camera_m", arm.GetElbowInCameraM(), w.ElbowInCameraM, tol.PointM)
				points(t, w.Side+".wrist_in_camera_m", arm.GetWristInCameraM(), w.WristInCameraM, tol.PointM)
			}
		})
	}
}
