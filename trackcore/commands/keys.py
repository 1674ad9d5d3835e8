"""`track keys`: make a CURVE key pair for the bus."""

from trackcore.commands._common import add_json, print_json

VERB = "keys"
HELP = ("make a CURVE key pair (NAME.key public, NAME.key_secret secret) for a broker or a client; "
        "required to run the bus on any non-loopback address; never replaces existing keys")
EXAMPLE = "track keys ./keys --name server"


def add_arguments(parser):
    parser.add_argument("output", help="the folder to write the two files into (made if missing)")
    parser.add_argument("--name", default="client", help="base name of the files (default: client)")
    add_json(parser, "print the folder and the two paths as JSON")


def run(args):
    from pathlib import Path

    from trackcore.bus.security import make_keypair
    from trackcore.errors import ParameterError

    if not args.name or Path(args.name).name != args.name or args.name in (".", ".."):
        raise ParameterError(f"--name {args.name!r}: a file name, without a folder")
    if Path(args.output).exists() and not Path(args.output).is_dir():
        raise ParameterError(f"{args.output}: exists and is not a folder")
    public, secret = make_keypair(args.output, args.name)
    if args.json:
        print_json({"output": args.output, "public": str(public), "secret": str(secret)})
    else:
        print(f"public key: {public}\nsecret key: {secret} (keep it private)")
    return 0
