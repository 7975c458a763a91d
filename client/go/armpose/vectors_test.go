package armpose_test

// Sends every shared test vector (tests/vectors/*.json, made by tools/gen_vectors.py from
// the Python reference library) to the server at $ARMPOSE_SERVER (host:port) and checks
// the answers within 1e-9 and the error codes. Skipped when ARMPOSE_SERVER is unset.
//
//	ARMPOSE_SERVER=127.0.0.1:50051 go test ./...

import (
	"context"
	"encoding/json"
	"fmt"
	"math"
	"os"
	"path/filepath"
	"strings"
	"testing"
	"time"

	"github.com/armpose/armpose/client/go/armpose"
	pb "github.com/armpose/armpose/client/go/armposepb"
)

const tol = 1e-9

type vector struct {
	Name          string          `json:"name"`
	Kind          string          `json:"kind"`
	Tags          []string        `json:"tags"`
	Request       json.RawMessage `json:"request"`
	Expected      json.RawMessage `json:"expected"`
	ExpectedError *struct {
		GrpcCode        string `json:"grpc_code"`
		Field           string `json:"field"`
		Frame           *int   `json:"frame"`
		Reason          string `json:"reason"`
		SolveFrameField string `json:"solve_frame_field"`
		BatchField      string `json:"batch_field"`
	} `json:"expected_error"`
}

type expCandidate struct {
	Slot              uint32             `json:"slot"`
	ElbowRoot         string             `json:"elbow_root"`
	WristRoot         string             `json:"wrist_root"`
	Plausible         bool               `json:"plausible"`
	Cost              map[string]float64 `json:"cost"`
	ElbowInCameraM    []float64          `json:"elbow_in_camera_m"`
	WristInCameraM    []float64          `json:"wrist_in_camera_m"`
	ElbowInTorsoM     []float64          `json:"elbow_in_torso_m"`
	WristInTorsoM     []float64          `json:"wrist_in_torso_m"`
	JointAnglesRad    []float64          `json:"joint_angles_rad"`
	IkBranch          uint32             `json:"ik_branch"`
	LimitDistanceRad  []float64          `json:"limit_distance_rad"`
	Flags             []string           `json:"flags"`
	ElbowMissM        float64            `json:"elbow_miss_m"`
	WristMissM        float64            `json:"wrist_miss_m"`
	ElbowIncidence    float64            `json:"elbow_incidence"`
	WristIncidence    float64            `json:"wrist_incidence"`
	ElbowCovarianceM2 [][]float64        `json:"elbow_covariance_m2"`
	WristCovarianceM2 [][]float64        `json:"wrist_covariance_m2"`
}

func flat(m [][]float64) []float64 {
	var out []float64
	for _, r := range m {
		out = append(out, r...)
	}
	return out
}

type expFrame struct {
	Status string `json:"status"`
	Error  *struct {
		Field  string `json:"field"`
		Reason string `json:"reason"`
	} `json:"error"`
	Candidates []expCandidate `json:"candidates"`
}

type expSolve struct {
	Frames []expFrame `json:"frames"`
}

type expFK struct {
	ElbowInTorsoM []float64   `json:"elbow_in_torso_m"`
	WristInTorsoM []float64   `json:"wrist_in_torso_m"`
	PointJacobian [][]float64 `json:"point_jacobian"`
}

func vectorsDir() string {
	if d := os.Getenv("ARMPOSE_VECTORS_DIR"); d != "" {
		return d
	}
	return filepath.Join("..", "..", "..", "tests", "vectors")
}

// readIndexed returns the files listed in dir/index.json ({"vectors": [{"file": ...}]}),
// read in index order, with their names.
func readIndexed(t *testing.T, dir string) (names []string, files [][]byte) {
	t.Helper()
	raw, err := os.ReadFile(filepath.Join(dir, "index.json"))
	if err != nil {
		t.Fatalf("read index: %v", err)
	}
	var index struct {
		Vectors []struct {
			File string `json:"file"`
		} `json:"vectors"`
	}
	if err := json.Unmarshal(raw, &index); err != nil {
		t.Fatal(err)
	}
	for _, e := range index.Vectors {
		b, err := os.ReadFile(filepath.Join(dir, e.File))
		if err != nil {
			t.Fatal(err)
		}
		names, files = append(names, e.File), append(files, b)
	}
	return names, files
}

func loadVectors(t *testing.T) []vector {
	t.Helper()
	names, files := readIndexed(t, vectorsDir())
	var out []vector
	for i, b := range files {
		var v vector
		if err := json.Unmarshal(b, &v); err != nil {
			t.Fatalf("%s: %v", names[i], err)
		}
		out = append(out, v)
	}
	if len(out) < 30 {
		t.Fatalf("only %d vectors", len(out))
	}
	return out
}

func client(t *testing.T) *armpose.Client {
	t.Helper()
	addr := os.Getenv("ARMPOSE_SERVER")
	if addr == "" {
		t.Skip("ARMPOSE_SERVER (host:port) not set")
	}
	c, err := armpose.Dial(addr)
	if err != nil {
		t.Fatal(err)
	}
	ctx, cancel := context.WithTimeout(context.Background(), 10*time.Second)
	defer cancel()
	if err := c.WaitHealthy(ctx, ""); err != nil {
		t.Fatal(err)
	}
	t.Cleanup(func() { c.Close() })
	return c
}

func near(a, b float64) bool {
	return math.Abs(a-b) <= tol*math.Max(1, math.Abs(b))
}

type checker struct {
	t    *testing.T
	name string
}

func (c checker) num(path string, got, want float64) {
	if !near(got, want) {
		c.t.Errorf("%s %s: got %.17g, want %.17g (|Δ| = %.3g > %g)", c.name, path, got, want, math.Abs(got-want), tol)
	}
}

func (c checker) nums(path string, got, want []float64) {
	if len(got) != len(want) {
		c.t.Errorf("%s %s: got %d values, want %d", c.name, path, len(got), len(want))
		return
	}
	for i := range got {
		c.num(fmt.Sprintf("%s[%d]", path, i), got[i], want[i])
	}
}

func vec(v *pb.Vec3) []float64 { return []float64{v.GetX(), v.GetY(), v.GetZ()} }

func flagBits(names []string) uint32 {
	var bits uint32
	for _, n := range names {
		bits |= uint32(pb.CandidateFlag_value["CANDIDATE_FLAG_"+n])
	}
	return bits
}

func (c checker) candidates(path string, got []*pb.Candidate, want []expCandidate) {
	if len(got) != len(want) {
		c.t.Errorf("%s %s: got %d candidates, want %d", c.name, path, len(got), len(want))
		return
	}
	for j, w := range want {
		g := got[j]
		p := fmt.Sprintf("%s.candidates[%d]", path, j)
		if g.GetSlot() != w.Slot || g.GetIkBranch() != w.IkBranch || g.GetPlausible() != w.Plausible ||
			g.GetFlags() != flagBits(w.Flags) ||
			g.GetElbowRoot().String() != "ROOT_"+strings.ToUpper(w.ElbowRoot) ||
			g.GetWristRoot().String() != "ROOT_"+strings.ToUpper(w.WristRoot) {
			c.t.Errorf("%s %s: slot/ik_branch/plausible/flags/roots got (%d, %d, %v, 0x%x, %v, %v), want (%d, %d, %v, 0x%x %v, %s, %s)",
				c.name, p, g.GetSlot(), g.GetIkBranch(), g.GetPlausible(), g.GetFlags(), g.GetElbowRoot(), g.GetWristRoot(),
				w.Slot, w.IkBranch, w.Plausible, flagBits(w.Flags), w.Flags, w.ElbowRoot, w.WristRoot)
		}
		c.nums(p+".elbow_in_camera_m", vec(g.GetElbowInCameraM()), w.ElbowInCameraM)
		c.nums(p+".wrist_in_camera_m", vec(g.GetWristInCameraM()), w.WristInCameraM)
		c.nums(p+".elbow_in_torso_m", vec(g.GetElbowInTorsoM()), w.ElbowInTorsoM)
		c.nums(p+".wrist_in_torso_m", vec(g.GetWristInTorsoM()), w.WristInTorsoM)
		c.nums(p+".joint_angles_rad", g.GetJointAnglesRad(), w.JointAnglesRad)
		c.nums(p+".limit_distance_rad", g.GetLimitDistanceRad(), w.LimitDistanceRad)
		c.num(p+".elbow_miss_m", g.GetElbowMissM(), w.ElbowMissM)
		c.num(p+".wrist_miss_m", g.GetWristMissM(), w.WristMissM)
		c.num(p+".elbow_incidence", g.GetElbowIncidence(), w.ElbowIncidence)
		c.num(p+".wrist_incidence", g.GetWristIncidence(), w.WristIncidence)
		cost := g.GetCost()
		c.num(p+".cost.limit", cost.GetLimit(), w.Cost["limit"])
		c.num(p+".cost.comfort", cost.GetComfort(), w.Cost["comfort"])
		c.num(p+".cost.geometry", cost.GetGeometry(), w.Cost["geometry"])
		c.num(p+".cost.motion", cost.GetMotion(), w.Cost["motion"])
		c.num(p+".cost.total", cost.GetTotal(), w.Cost["total"])
		c.nums(p+".elbow_covariance_m2", g.GetElbowCovarianceM2(), flat(w.ElbowCovarianceM2))
		c.nums(p+".wrist_covariance_m2", g.GetWristCovarianceM2(), flat(w.WristCovarianceM2))
	}
}

func wireStatus(name string) int32 { return pb.FrameStatus_value["FRAME_STATUS_"+name] }

func request(t *testing.T, v vector) *armpose.JSONRequest {
	var doc map[string]any
	if err := json.Unmarshal(v.Request, &doc); err != nil {
		t.Fatal(err)
	}
	r, err := armpose.NewJSONRequest(doc)
	if err != nil {
		t.Fatalf("%s: %v", v.Name, err)
	}
	return r
}

// SolveFrame: every frame of every solve vector, one call each.
func TestVectorsSolveFrame(t *testing.T) {
	c := client(t)
	for _, v := range loadVectors(t) {
		if v.Kind != "solve" {
			continue
		}
		t.Run(v.Name, func(t *testing.T) {
			r := request(t, v)
			var exp expSolve
			if v.Expected != nil {
				if err := json.Unmarshal(v.Expected, &exp); err != nil {
					t.Fatal(err)
				}
			}
			ck := checker{t, v.Name}
			for i := 0; i < r.FrameCount(); i++ {
				req, err := r.SolveFrameRequest(i)
				if err != nil {
					t.Fatal(err)
				}
				res, err := c.SolveFrame(context.Background(), req)
				// The frame's expected error: a frame error, or a request-wide one.
				wantErr := v.ExpectedError != nil && (exp.Frames == nil || exp.Frames[i].Error != nil)
				if wantErr {
					if armpose.Code(err).String() != "InvalidArgument" {
						t.Errorf("%s frame %d: got %v, want INVALID_ARGUMENT", v.Name, i, err)
						continue
					}
					if want := v.ExpectedError.SolveFrameField; want != "" && !strings.HasPrefix(armpose.Field(err), want) {
						t.Errorf("%s frame %d: BadRequest field %q, want a path starting with %q (%v)", v.Name, i,
							armpose.Field(err), want, err)
					}
					continue
				}
				if err != nil {
					t.Errorf("%s frame %d: %v", v.Name, i, err)
					continue
				}
				want := exp.Frames[i]
				if int32(res.GetStatus()) != wireStatus(want.Status) {
					t.Errorf("%s frame %d: status %v, want %s", v.Name, i, res.GetStatus(), want.Status)
				}
				ck.candidates(fmt.Sprintf("frames[%d]", i), res.GetCandidates(), want.Candidates)
			}
		})
	}
}

// SolveBatch: each solve vector as one batch; bad frames come back by index.
func TestVectorsSolveBatch(t *testing.T) {
	c := client(t)
	for _, v := range loadVectors(t) {
		if v.Kind != "solve" {
			continue
		}
		t.Run(v.Name, func(t *testing.T) {
			r := request(t, v)
			var exp expSolve
			if v.Expected != nil {
				if err := json.Unmarshal(v.Expected, &exp); err != nil {
					t.Fatal(err)
				}
			}
			req, err := r.SolveBatchRequest(0, r.FrameCount())
			if err != nil {
				t.Fatal(err)
			}
			res, err := c.SolveBatch(context.Background(), req)
			if exp.Frames == nil { // a request-wide error
				if armpose.Code(err).String() != "InvalidArgument" {
					t.Errorf("%s: got %v, want INVALID_ARGUMENT (%s)", v.Name, err, v.ExpectedError.Field)
				}
				return
			}
			if err != nil && v.ExpectedError != nil && armpose.Code(err).String() == "InvalidArgument" &&
				strings.Contains(armpose.Field(err), v.ExpectedError.BatchField) {
				// The bad value is request-wide on the wire (e.g. SolveBatchRequest.upper_arm_m):
				// the documented policy fails the whole call.
				t.Logf("%s: call failed as a request-wide error: field %q", v.Name, armpose.Field(err))
				return
			}
			if err != nil {
				t.Fatalf("%s: %v", v.Name, err)
			}
			per, err := armpose.CandidatesPerFrame(res.GetCandidates())
			if err != nil {
				t.Fatal(err)
			}
			status, _ := armpose.Ints(res.GetStatus())
			if len(per) != len(exp.Frames) || len(status) != len(exp.Frames) {
				t.Fatalf("%s: %d frames answered, want %d", v.Name, len(per), len(exp.Frames))
			}
			ck := checker{t, v.Name}
			var wantErrors []int
			for i, want := range exp.Frames {
				if status[i] != wireStatus(want.Status) {
					t.Errorf("%s frame %d: status %d, want %s", v.Name, i, status[i], want.Status)
				}
				if want.Error != nil {
					wantErrors = append(wantErrors, i)
				}
				ck.candidates(fmt.Sprintf("frames[%d]", i), per[i], want.Candidates)
			}
			if len(res.GetErrors()) != len(wantErrors) {
				t.Fatalf("%s: %d frame errors, want %d (%v)", v.Name, len(res.GetErrors()), len(wantErrors), res.GetErrors())
			}
			for k, e := range res.GetErrors() {
				if int(e.GetFrameIndex()) != wantErrors[k] {
					t.Errorf("%s: error %d at frame %d, want frame %d", v.Name, k, e.GetFrameIndex(), wantErrors[k])
				}
				if want := v.ExpectedError.BatchField; want != "" && !strings.HasPrefix(e.GetField(), want) {
					t.Errorf("%s: FrameError.field %q, want %q", v.Name, e.GetField(), want)
				}
			}
		})
	}
}

// TrackSequence with the per-frame decoder ("single"): every frame's final row equals
// its single-frame answer. Multi-frame vectors, sent in chunks of 5 frames.
func TestVectorsTrackSequence(t *testing.T) {
	c := client(t)
	for _, v := range loadVectors(t) {
		if v.Kind != "solve" || v.Expected == nil || !hasTag(v, "multi_frame") {
			continue
		}
		t.Run(v.Name, func(t *testing.T) {
			r := request(t, v)
			var exp expSolve
			if err := json.Unmarshal(v.Expected, &exp); err != nil {
				t.Fatal(err)
			}
			cfg, err := r.TrackConfig("single", 0)
			if err != nil {
				t.Fatal(err)
			}
			var chunks []*pb.FrameArrays
			for b := 0; b < r.FrameCount(); b += 5 {
				ch, err := r.FrameArrays(b, b+5)
				if err != nil {
					t.Fatal(err)
				}
				chunks = append(chunks, ch)
			}
			responses, err := c.TrackAll(context.Background(), cfg, chunks)
			if err != nil {
				t.Fatalf("%s: %v", v.Name, err)
			}
			seen := make([]bool, len(exp.Frames))
			ck := checker{t, v.Name}
			for _, res := range responses {
				idx, _ := armpose.Ints(res.GetFrameIndex())
				fin, _ := armpose.Ints(res.GetIsFinal())
				st, _ := armpose.Ints(res.GetStatus())
				if len(idx) == 0 {
					continue
				}
				per, err := armpose.CandidatesPerFrame(res.GetCandidates())
				if err != nil {
					t.Fatal(err)
				}
				for m, i := range idx {
					if fin[m] == 0 {
						continue
					}
					if int(i) >= len(seen) || seen[i] {
						t.Errorf("%s: unexpected or repeated final row for frame %d", v.Name, i)
						continue
					}
					seen[i] = true
					if st[m] != wireStatus(exp.Frames[i].Status) {
						t.Errorf("%s frame %d: status %d, want %s", v.Name, i, st[m], exp.Frames[i].Status)
					}
					ck.candidates(fmt.Sprintf("frames[%d]", i), per[m], exp.Frames[i].Candidates)
				}
			}
			for i, s := range seen {
				if !s {
					t.Errorf("%s: no final row for frame %d", v.Name, i)
				}
			}
		})
	}
}

func TestVectorsForwardKinematicsAndJacobian(t *testing.T) {
	c := client(t)
	for _, v := range loadVectors(t) {
		if v.Kind != "forward_kinematics" {
			continue
		}
		t.Run(v.Name, func(t *testing.T) {
			var in struct {
				Q        []float64 `json:"joint_angles_rad"`
				UpperArm *float64  `json:"upper_arm_m"`
				Forearm  *float64  `json:"forearm_m"`
			}
			var exp expFK
			if err := json.Unmarshal(v.Request, &in); err != nil {
				t.Fatal(err)
			}
			if err := json.Unmarshal(v.Expected, &exp); err != nil {
				t.Fatal(err)
			}
			ck := checker{t, v.Name}
			fk, err := c.ForwardKinematics(context.Background(), &pb.ForwardKinematicsRequest{
				JointAnglesRad: in.Q, UpperArmM: in.UpperArm, ForearmM: in.Forearm})
			if err != nil {
				t.Fatal(err)
			}
			ck.nums("fk.elbow_in_torso_m", vec(fk.GetElbowInTorsoM()), exp.ElbowInTorsoM)
			ck.nums("fk.wrist_in_torso_m", vec(fk.GetWristInTorsoM()), exp.WristInTorsoM)
			jac, err := c.Jacobian(context.Background(), &pb.JacobianRequest{
				JointAnglesRad: in.Q, UpperArmM: in.UpperArm, ForearmM: in.Forearm})
			if err != nil {
				t.Fatal(err)
			}
			if jac.GetRows() != 6 || jac.GetCols() != 4 {
				t.Errorf("%s: jacobian %dx%d, want 6x4", v.Name, jac.GetRows(), jac.GetCols())
			}
			var flat []float64
			for _, row := range exp.PointJacobian {
				flat = append(flat, row...)
			}
			ck.nums("jacobian", jac.GetJacobian(), flat)
			ck.nums("jacobian.elbow_in_torso_m", vec(jac.GetElbowInTorsoM()), exp.ElbowInTorsoM)
			ck.nums("jacobian.wrist_in_torso_m", vec(jac.GetWristInTorsoM()), exp.WristInTorsoM)
		})
	}
}

func TestGetModel(t *testing.T) {
	c := client(t)
	m, err := c.GetModel(context.Background())
	if err != nil {
		t.Fatal(err)
	}
	if len(m.GetRows()) != 5 || m.GetUrdf() == "" || m.GetModeledSide() != pb.ArmSide_ARM_SIDE_RIGHT {
		t.Errorf("model: %d rows, urdf %d bytes, side %v", len(m.GetRows()), len(m.GetUrdf()), m.GetModeledSide())
	}
}

func TestCheckMotionAnswers(t *testing.T) {
	c := client(t)
	q := make([]float64, 0, 40)
	ts := make([]float64, 0, 10)
	for i := 0; i < 10; i++ {
		ts = append(ts, float64(i)/30)
		q = append(q, 3.6, 1.3+0.01*float64(i), 1.57, 1.2)
	}
	res, err := c.CheckMotion(context.Background(), &pb.CheckMotionRequest{
		TimestampsS: armpose.Float64Array(ts, 10), JointAnglesRad: armpose.Float64Array(q, 10, 4)})
	if armpose.Code(err).String() == "Unimplemented" {
		t.Skipf("CheckMotion not implemented by this server: %v", err)
	}
	if err != nil {
		t.Fatal(err)
	}
	vel, err := armpose.Doubles(res.GetVelocityRadS())
	if err != nil || len(vel) != 40 {
		t.Fatalf("velocity: %d values (%v), want 40", len(vel), err)
	}
	if !near(vel[4*5+1], 0.3) {
		t.Errorf("q2 velocity at frame 5: %g rad/s, want 0.3", vel[4*5+1])
	}
	if len(res.GetViolations()) != 0 {
		t.Errorf("slow motion has violations: %v", res.GetViolations())
	}
}

func hasTag(v vector, tag string) bool {
	for _, t := range v.Tags {
		if t == tag {
			return true
		}
	}
	return false
}
