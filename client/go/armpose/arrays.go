package armpose

import (
	"encoding/binary"
	"fmt"
	"math"

	pb "github.com/armpose/armpose/client/go/armposepb"
)

// Float64Array packs values (C order) of the given shape as little-endian float64 bytes.
// It panics when len(values) != prod(shape), a programming error.
func Float64Array(values []float64, shape ...uint32) *pb.Float64Array {
	n := 1
	for _, d := range shape {
		n *= int(d)
	}
	if n != len(values) {
		panic(fmt.Sprintf("armpose.Float64Array: %d values do not fill shape %v", len(values), shape))
	}
	data := make([]byte, 8*len(values))
	for i, v := range values {
		binary.LittleEndian.PutUint64(data[8*i:], math.Float64bits(v))
	}
	return &pb.Float64Array{Shape: shape, Data: data}
}

// Doubles returns the values of a Float64Array (from Data or Values), C order.
func Doubles(a *pb.Float64Array) ([]float64, error) {
	if a == nil {
		return nil, nil
	}
	if len(a.GetData()) > 0 {
		if len(a.Data)%8 != 0 {
			return nil, fmt.Errorf("Float64Array.data: %d bytes is not a multiple of 8", len(a.Data))
		}
		out := make([]float64, len(a.Data)/8)
		for i := range out {
			out[i] = math.Float64frombits(binary.LittleEndian.Uint64(a.Data[8*i:]))
		}
		return out, nil
	}
	return append([]float64(nil), a.GetValues()...), nil
}

// Ints returns the values of an Int32Array (from Data or Values), C order.
func Ints(a *pb.Int32Array) ([]int32, error) {
	if a == nil {
		return nil, nil
	}
	if len(a.GetData()) > 0 {
		if len(a.Data)%4 != 0 {
			return nil, fmt.Errorf("Int32Array.data: %d bytes is not a multiple of 4", len(a.Data))
		}
		out := make([]int32, len(a.Data)/4)
		for i := range out {
			out[i] = int32(binary.LittleEndian.Uint32(a.Data[4*i:]))
		}
		return out, nil
	}
	return append([]int32(nil), a.GetValues()...), nil
}

// CandidatesPerFrame rebuilds, for each of the N frames of a SolveBatch or
// TrackSequence answer, its candidates (best first) as Candidate messages, so batch and
// single-frame answers can be handled alike. Padding (past count[i]) is dropped.
func CandidatesPerFrame(a *pb.CandidateArrays) ([][]*pb.Candidate, error) {
	count, err := Ints(a.GetCount())
	if err != nil {
		return nil, err
	}
	n, k := len(count), int(a.GetCandidatesPerFrame())
	var firstErr error
	ints := func(name string, x *pb.Int32Array, per int) []int32 {
		v, err := Ints(x)
		if err == nil && len(v) != n*k*per {
			err = fmt.Errorf("CandidateArrays.%s: %d values, expected %d", name, len(v), n*k*per)
		}
		if err != nil && firstErr == nil {
			firstErr = err
		}
		return v
	}
	dbl := func(name string, x *pb.Float64Array, per int) []float64 {
		v, err := Doubles(x)
		if err == nil && len(v) != n*k*per {
			err = fmt.Errorf("CandidateArrays.%s: %d values, expected %d", name, len(v), n*k*per)
		}
		if err != nil && firstErr == nil {
			firstErr = err
		}
		return v
	}
	slot := ints("slot", a.GetSlot(), 1)
	ik := ints("ik_branch", a.GetIkBranch(), 1)
	flags := ints("flags", a.GetFlags(), 1)
	plausible := ints("plausible", a.GetPlausible(), 1)
	ec := dbl("elbow_in_camera_m", a.GetElbowInCameraM(), 3)
	wc := dbl("wrist_in_camera_m", a.GetWristInCameraM(), 3)
	et := dbl("elbow_in_torso_m", a.GetElbowInTorsoM(), 3)
	wt := dbl("wrist_in_torso_m", a.GetWristInTorsoM(), 3)
	q := dbl("joint_angles_rad", a.GetJointAnglesRad(), 4)
	ld := dbl("limit_distance_rad", a.GetLimitDistanceRad(), 4)
	em := dbl("elbow_miss_m", a.GetElbowMissM(), 1)
	wm := dbl("wrist_miss_m", a.GetWristMissM(), 1)
	ei := dbl("elbow_incidence", a.GetElbowIncidence(), 1)
	wi := dbl("wrist_incidence", a.GetWristIncidence(), 1)
	cost := dbl("cost", a.GetCost(), 5)
	ecov, _ := Doubles(a.GetElbowCovarianceM2())
	wcov, _ := Doubles(a.GetWristCovarianceM2())
	if firstErr != nil {
		return nil, firstErr
	}
	vec3 := func(v []float64, r int) *pb.Vec3 { return &pb.Vec3{X: v[3*r], Y: v[3*r+1], Z: v[3*r+2]} }
	root := func(i int32) pb.Root {
		if i == 0 {
			return pb.Root_ROOT_NEAR
		}
		return pb.Root_ROOT_FAR
	}
	out := make([][]*pb.Candidate, n)
	for i := 0; i < n; i++ {
		valid := int(count[i])
		if valid > k {
			valid = k
		}
		for j := 0; j < valid; j++ {
			r := i*k + j
			c := &pb.Candidate{
				Slot: uint32(slot[r]), ElbowRoot: root(slot[r] / 2), WristRoot: root(slot[r] % 2),
				ElbowInCameraM: vec3(ec, r), WristInCameraM: vec3(wc, r),
				ElbowInTorsoM: vec3(et, r), WristInTorsoM: vec3(wt, r),
				JointAnglesRad:   append([]float64(nil), q[4*r:4*r+4]...),
				IkBranch:         uint32(ik[r]),
				LimitDistanceRad: append([]float64(nil), ld[4*r:4*r+4]...),
				Flags:            uint32(flags[r]),
				ElbowMissM:       em[r], WristMissM: wm[r], ElbowIncidence: ei[r], WristIncidence: wi[r],
				Cost: &pb.CostParts{Limit: cost[5*r], Comfort: cost[5*r+1], Geometry: cost[5*r+2],
					Motion: cost[5*r+3], Total: cost[5*r+4]},
				Plausible: plausible[r] != 0,
			}
			if len(ecov) == n*k*9 {
				c.ElbowCovarianceM2 = append([]float64(nil), ecov[9*r:9*r+9]...)
			}
			if len(wcov) == n*k*9 {
				c.WristCovarianceM2 = append([]float64(nil), wcov[9*r:9*r+9]...)
			}
			out[i] = append(out[i], c)
		}
	}
	return out, nil
}
