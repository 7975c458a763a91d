package armpose

// TLS credentials and bearer tokens (server side: `armpose serve --tls-cert/--tls-key/
// --tls-client-ca/--token-file`, docs/SECURITY.md):
//
//	tlsOpt, err := armpose.WithTLS("ca.pem", "client.pem", "client-key.pem") // mTLS; "", "" for TLS only
//	c, err := armpose.Dial("server.example:50051", tlsOpt, armpose.WithToken(token))

import (
	"context"
	"crypto/tls"
	"crypto/x509"
	"errors"
	"fmt"
	"os"
	"strings"

	"google.golang.org/grpc"
	"google.golang.org/grpc/credentials"
)

// WithTLS returns the dial option of a TLS connection. caFile is the PEM CA the server's
// certificate must chain to ("" = the system roots); certFile and keyFile are the client
// certificate and key for servers that require mutual TLS (both or neither).
func WithTLS(caFile, certFile, keyFile string) (grpc.DialOption, error) {
	cfg := &tls.Config{MinVersion: tls.VersionTLS12}
	if caFile != "" {
		pem, err := os.ReadFile(caFile)
		if err != nil {
			return nil, fmt.Errorf("armpose: CA: %w", err)
		}
		pool := x509.NewCertPool()
		if !pool.AppendCertsFromPEM(pem) {
			return nil, fmt.Errorf("armpose: CA: no PEM certificate in %s", caFile)
		}
		cfg.RootCAs = pool
	}
	if (certFile == "") != (keyFile == "") {
		return nil, errors.New("armpose: a client certificate needs its key (certFile and keyFile, or neither)")
	}
	if certFile != "" {
		pair, err := tls.LoadX509KeyPair(certFile, keyFile)
		if err != nil {
			return nil, fmt.Errorf("armpose: client certificate: %w", err)
		}
		cfg.Certificates = []tls.Certificate{pair}
	}
	return grpc.WithTransportCredentials(credentials.NewTLS(cfg)), nil
}

// bearer sends "authorization: Bearer <token>" with every call.
type bearer string

func (b bearer) GetRequestMetadata(context.Context, ...string) (map[string]string, error) {
	return map[string]string{"authorization": "Bearer " + string(b)}, nil
}

// RequireTransportSecurity is false so that a loopback plaintext server with
// --token-file can be used; across a network, use WithTLS as well.
func (b bearer) RequireTransportSecurity() bool { return false }

// WithToken returns the dial option that sends token on every call (servers started
// with --token-file).
func WithToken(token string) grpc.DialOption { return grpc.WithPerRPCCredentials(bearer(token)) }

// ReadToken returns the first token of a token file (one per line; blank lines and '#'
// comments skipped).
func ReadToken(path string) (string, error) {
	data, err := os.ReadFile(path)
	if err != nil {
		return "", fmt.Errorf("armpose: token file: %w", err)
	}
	for _, line := range strings.Split(string(data), "\n") {
		if t := strings.TrimSpace(line); t != "" && !strings.HasPrefix(t, "#") {
			return t, nil
		}
	}
	return "", fmt.Errorf("armpose: token file %s: no token", path)
}
