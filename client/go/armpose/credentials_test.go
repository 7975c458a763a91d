package armpose_test

// TLS, mutual TLS and bearer tokens against the servers .ci/test-clients.sh starts
// (ARMPOSE_TLS_SERVER, ARMPOSE_MTLS_SERVER, ARMPOSE_TLS_CA, ARMPOSE_TLS_CLIENT_CERT,
// ARMPOSE_TLS_CLIENT_KEY, ARMPOSE_TOKEN). Skipped when unset, unless
// ARMPOSE_REQUIRE_SECURITY_TESTS=1 (then they fail).

import (
	"context"
	"os"
	"testing"
	"time"

	"github.com/armpose/armpose/client/go/armpose"
	pb "github.com/armpose/armpose/client/go/armposepb"
	"google.golang.org/grpc"
	"google.golang.org/grpc/codes"
)

func secEnv(t *testing.T, name string) string {
	t.Helper()
	v := os.Getenv(name)
	if v == "" {
		if os.Getenv("ARMPOSE_REQUIRE_SECURITY_TESTS") == "1" {
			t.Fatalf("%s not set", name)
		}
		t.Skipf("%s not set", name)
	}
	return v
}

// dialSec connects to the server in env var server; tls false = plaintext.
func dialSec(t *testing.T, server, token string, tls, clientCert bool) *armpose.Client {
	t.Helper()
	var opts []grpc.DialOption
	if tls {
		cert, key := "", ""
		if clientCert {
			cert, key = os.Getenv("ARMPOSE_TLS_CLIENT_CERT"), os.Getenv("ARMPOSE_TLS_CLIENT_KEY")
		}
		o, err := armpose.WithTLS(os.Getenv("ARMPOSE_TLS_CA"), cert, key)
		if err != nil {
			t.Fatal(err)
		}
		opts = append(opts, o)
	}
	if token != "" {
		opts = append(opts, armpose.WithToken(token))
	}
	c, err := armpose.Dial(secEnv(t, server), opts...)
	if err != nil {
		t.Fatal(err)
	}
	c.Timeout = 10 * time.Second
	t.Cleanup(func() { c.Close() })
	return c
}

func getModelCode(c *armpose.Client) codes.Code {
	_, err := c.GetModel(context.Background())
	return armpose.Code(err)
}

func oneChunk() []*pb.FrameArrays {
	return []*pb.FrameArrays{{
		ElbowPx: armpose.Float64Array([]float64{900, 700}, 1, 2), WristPx: armpose.Float64Array([]float64{880, 860}, 1, 2),
		ShoulderInCameraM: armpose.Float64Array([]float64{-0.1, 0.05, 2.5}, 1, 3),
		TimestampsS:       armpose.Float64Array([]float64{0}, 1),
	}}
}

var trackConfig = &pb.TrackConfig{Camera: &pb.Camera{FxPx: 1400, FyPx: 1400, CxPx: 960, CyPx: 540}}

func TestTLSTokenServed(t *testing.T) {
	c := dialSec(t, "ARMPOSE_TLS_SERVER", secEnv(t, "ARMPOSE_TOKEN"), true, false)
	if code := getModelCode(c); code != codes.OK {
		t.Fatalf("GetModel with TLS and token: %v", code)
	}
	ctx, cancel := context.WithTimeout(context.Background(), 10*time.Second)
	defer cancel()
	if res, err := c.TrackAll(ctx, trackConfig, oneChunk()); err != nil || len(res) == 0 {
		t.Fatalf("TrackSequence with TLS and token: %v (%d answers)", err, len(res))
	}
}

func TestTLSWithoutValidTokenUnauthenticated(t *testing.T) {
	for _, token := range []string{"", "tok-not-one-of-the-server-tokens"} {
		c := dialSec(t, "ARMPOSE_TLS_SERVER", token, true, false)
		if code := getModelCode(c); code != codes.Unauthenticated {
			t.Errorf("GetModel, token %q: %v, want Unauthenticated", token, code)
		}
		ctx, cancel := context.WithTimeout(context.Background(), 10*time.Second)
		_, err := c.TrackAll(ctx, trackConfig, oneChunk())
		cancel()
		if armpose.Code(err) != codes.Unauthenticated {
			t.Errorf("TrackSequence, token %q: %v, want Unauthenticated", token, err)
		}
	}
}

func TestTLSPlaintextClientRefused(t *testing.T) {
	c := dialSec(t, "ARMPOSE_TLS_SERVER", os.Getenv("ARMPOSE_TOKEN"), false, false)
	if code := getModelCode(c); code != codes.Unavailable {
		t.Fatalf("plaintext to a TLS server: %v, want Unavailable", code)
	}
}

func TestMutualTLS(t *testing.T) {
	token := secEnv(t, "ARMPOSE_TOKEN")
	if code := getModelCode(dialSec(t, "ARMPOSE_MTLS_SERVER", token, true, true)); code != codes.OK {
		t.Errorf("certificate + token: %v, want OK", code)
	}
	if code := getModelCode(dialSec(t, "ARMPOSE_MTLS_SERVER", "", true, true)); code != codes.Unauthenticated {
		t.Errorf("certificate, no token: %v, want Unauthenticated", code)
	}
	// No client certificate: the handshake fails before any call, reported as Unavailable.
	if code := getModelCode(dialSec(t, "ARMPOSE_MTLS_SERVER", token, true, false)); code != codes.Unavailable {
		t.Errorf("no client certificate: %v, want Unavailable", code)
	}
}

func TestCredentialFilesErrors(t *testing.T) {
	if _, err := armpose.WithTLS("/nonexistent/ca.pem", "", ""); err == nil {
		t.Error("missing CA accepted")
	}
	if _, err := armpose.WithTLS("", "/tmp/cert.pem", ""); err == nil {
		t.Error("certificate without key accepted")
	}
	if _, err := armpose.ReadToken("/nonexistent/token"); err == nil {
		t.Error("missing token file accepted")
	}
}
