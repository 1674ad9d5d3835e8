"""`track keys`: make a CURVE key pair for the bus."""

VERB = "keys"
HELP = ("make a CURVE key pair (NAME.key public, NAME.key_secret secret) for a broker or a client; "
        "required to run the bus on any non-loopback address")
EXAMPLE = "track keys ./keys --name server"


def add_arguments(parser):
    parser.add_argument("directory", help="where to write the two files")
    parser.add_argument("--name", default="client", help="base name of the files (default: client)")
    parser.add_argument("--json", action="store_true", help="print the two paths as JSON")


def run(args):
    import json

    from trackcore.bus.security import make_keypair

    public, secret = make_keypair(args.directory, args.name)
    if args.json:
        print(json.dumps({"public": str(public), "secret": str(secret)}))
    else:
        print(f"public key: {public}\nsecret key: {secret} (keep it private)")
    return 0
